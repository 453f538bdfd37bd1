/* jaxcontact LAMMPS plugin: friction (a tangential spring with Coulomb's limit) and rolling
   resistance beside the power-law normal force, and the per-atom contact history they keep.
   Shared by the pair style jc/powerlaw and the wall fixes jc/wall/powerlaw and jc/wall/region.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   The models are those of LAMMPS's pair style granular, written here afresh so that Coulomb's
   limit sees the whole power-law normal force:

   - tangential linear_history kt xt mu: a spring of stiffness kt (N/m) on the tangential
     displacement xi accumulated since first touch, a dashpot, and Coulomb's limit
     |Ft| <= mu |Fn| (mu dimensionless), where Fn is the whole normal force (spring and dashpot).
   - tangential mindlin kt xt mu: the same with the stiffness kt a (kt in Pa, e.g. 8 G*), where
     a = sqrt(R* delta) (m) is Hertz's contact radius.
   - rolling sds kr gr mur: a spring kr (N/m) and dashpot gr (N s/m) on the rolling displacement,
     limited to mur |Fn| (mur dimensionless); the torque is R* n x Fr.

   The tangential dashpot is the normal one's law applied to the sliding velocity vt (m/s):
   Fd = xt C delta^beta |vt|^(gamma-1) vt, with xt dimensionless. For gamma = 1 it is LAMMPS's
   xt times the normal damping prefactor. Each step the stored displacement is turned into the
   current tangent plane (keeping its length), then advanced by dt times the sliding (rolling)
   velocity; where a force exceeds its limit it is scaled down to it and the displacement is set
   to the one that gives the limited force.
*/

#ifndef JC_FRICTION_H
#define JC_FRICTION_H

#include "jc_powerlaw.h"

#include "lmptype.h"
#include "memory.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

namespace JaxContact {

enum class Tangential { NONE, LINEAR_HISTORY, MINDLIN };

// The tangential and rolling models of one type pair or wall (see the file's comment).
struct Friction {
  Tangential tangential = Tangential::NONE;
  double kt = 0.0, xt = 0.0, mu = 0.0;
  int rolling = 0;
  double kr = 0.0, gr = 0.0, mur = 0.0;
  bool any() const { return tangential != Tangential::NONE || rolling; }
};

// The number of doubles of history one contact keeps: the tangential and rolling displacements.
constexpr int NHISTORY = 6;

// One contact's coefficients, parsed from LAMMPS's words.
struct ContactLaw {
  PowerLaw normal;
  Friction friction;
};

inline double dot(const double a[3], const double b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross(const double a[3], const double b[3], double out[3])
{
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// Reads `hertz Estar C beta gamma` or `K alpha C beta gamma` at args[at...] into law; returns the
// index after them, or -1 with `problem` set.
inline int parse_normal(int narg, char **args, int at, PowerLaw &law, std::string &problem)
{
  if (at + 5 > narg) {
    problem = "expected K alpha C beta gamma, or hertz Estar C beta gamma";
    return -1;
  }
  char *end = nullptr;
  double values[5];
  const int first = strcmp(args[at], "hertz") == 0 ? 1 : 0;
  for (int k = first; k < 5; k++) {
    values[k] = std::strtod(args[at + k], &end);
    if (end == args[at + k] || *end != '\0') {
      problem = std::string("not a number: ") + args[at + k];
      return -1;
    }
  }
  if (first) {
    law.hertz_modulus = values[1];
    law.alpha = 1.5;
  } else {
    law.K = values[0];
    law.alpha = values[1];
  }
  law.C = values[2];
  law.beta = values[3];
  law.gamma = values[4];
  problem = check(law);
  return problem.empty() ? at + 5 : -1;
}

// Reads the optional keywords `tangential linear_history|mindlin kt xt mu`,
// `tangential linear_nohistory 0 0` (frictionless), `rolling sds kr gr mur` and `limit_damping`
// at args[at...], stopping at the first other word; returns its index, or -1 with `problem` set.
inline int parse_friction(int narg, char **args, int at, ContactLaw &law, std::string &problem)
{
  auto numbers = [&](int from, int count, double *out) {
    if (from + count > narg) return false;
    char *end = nullptr;
    for (int k = 0; k < count; k++) {
      out[k] = std::strtod(args[from + k], &end);
      if (end == args[from + k] || *end != '\0' || !std::isfinite(out[k]) || out[k] < 0.0)
        return false;
    }
    return true;
  };
  Friction &f = law.friction;
  while (at < narg) {
    if (strcmp(args[at], "limit_damping") == 0) {
      law.normal.limit_damping = 1;
      at += 1;
    } else if (strcmp(args[at], "tangential") == 0 && at + 1 < narg) {
      const char *style = args[at + 1];
      double v[3];
      if (strcmp(style, "linear_nohistory") == 0) {
        if (!numbers(at + 2, 2, v) || v[0] != 0.0 || v[1] != 0.0) {
          problem = "only the frictionless `tangential linear_nohistory 0 0` is supported";
          return -1;
        }
        f.tangential = Tangential::NONE;
        at += 4;
        continue;
      }
      if (strcmp(style, "linear_history") == 0) f.tangential = Tangential::LINEAR_HISTORY;
      else if (strcmp(style, "mindlin") == 0) f.tangential = Tangential::MINDLIN;
      else {
        problem = std::string("unknown tangential model ") + style +
            " (linear_history, mindlin, linear_nohistory 0 0)";
        return -1;
      }
      if (!numbers(at + 2, 3, v) || !(v[0] > 0.0)) {
        problem = std::string("tangential ") + style + " needs kt > 0, xt >= 0, mu >= 0";
        return -1;
      }
      f.kt = v[0];
      f.xt = v[1];
      f.mu = v[2];
      at += 5;
    } else if (strcmp(args[at], "rolling") == 0 && at + 1 < narg) {
      double v[3];
      if (strcmp(args[at + 1], "sds") != 0 || !numbers(at + 2, 3, v) || !(v[0] > 0.0)) {
        problem = "rolling needs `sds kr gr mur` with kr > 0, gr >= 0, mur >= 0";
        return -1;
      }
      f.rolling = 1;
      f.kr = v[0];
      f.gr = v[1];
      f.mur = v[2];
      at += 5;
    } else {
      return at;
    }
  }
  return at;
}

// Turns the displacement xi into the plane normal to n, keeping its length.
inline void into_plane(double xi[3], const double n[3])
{
  const double along = dot(xi, n);
  if (along == 0.0) return;
  const double length = std::sqrt(dot(xi, xi));
  for (int k = 0; k < 3; k++) xi[k] -= along * n[k];
  const double left = std::sqrt(dot(xi, xi));
  const double scale = left > 0.0 ? length / left : 0.0;
  for (int k = 0; k < 3; k++) xi[k] *= scale;
}

// A spring k (N/m) on the displacement xi (m) and a dashpot force damp (N), limited to `limit`
// (N): writes the force into out (N); where it is limited, xi becomes the displacement that
// gives the limited force.
inline void limited_spring(double k, double xi[3], const double damp[3], double limit, double out[3])
{
  for (int c = 0; c < 3; c++) out[c] = -k * xi[c] - damp[c];
  const double size = std::sqrt(dot(out, out));
  if (size <= limit) return;
  const double scale = size > 0.0 ? limit / size : 0.0;
  for (int c = 0; c < 3; c++) {
    out[c] *= scale;
    xi[c] = -(out[c] + damp[c]) / k;
  }
}

// The tangential force fs (N) and rolling force fr (N) of one contact with the normal force fn
// (N), unit normal n (pointing to the body the forces act on), overlap delta (m), effective
// radius reff (m), sliding velocity vt (m/s, of that body relative to the other at the contact,
// in the tangent plane) and rolling velocity vr (m/s). history holds NHISTORY doubles (the
// tangential, then the rolling displacement, m); where `advance`, they move on by dt (s).
inline void friction_forces(const ContactLaw &law, double fn, const double n[3], double delta,
                            double reff, const double vt[3], const double vr[3], double dt,
                            bool advance, double *history, double fs[3], double fr[3])
{
  const Friction &f = law.friction;
  const double bound = std::fabs(fn);
  fs[0] = fs[1] = fs[2] = 0.0;
  fr[0] = fr[1] = fr[2] = 0.0;
  if (f.tangential != Tangential::NONE) {
    double *xi = history;
    if (advance) {
      into_plane(xi, n);
      for (int c = 0; c < 3; c++) xi[c] += dt * vt[c];
    }
    const double k =
        f.tangential == Tangential::MINDLIN ? f.kt * std::sqrt(reff * delta) : f.kt;
    double damp[3] = {0.0, 0.0, 0.0};
    const PowerLaw &p = law.normal;
    const double speed = std::sqrt(dot(vt, vt));
    if (f.xt > 0.0 && p.C > 0.0 && speed > 0.0) {
      const double eta = f.xt * p.C * power(delta, p.beta) * power(speed, p.gamma) / speed;
      for (int c = 0; c < 3; c++) damp[c] = eta * vt[c];
    }
    if (k > 0.0) limited_spring(k, xi, damp, f.mu * bound, fs);
  }
  if (f.rolling) {
    double *xr = history + 3;
    if (advance) {
      into_plane(xr, n);
      for (int c = 0; c < 3; c++) xr[c] += dt * vr[c];
    }
    const double damp[3] = {f.gr * vr[0], f.gr * vr[1], f.gr * vr[2]};
    limited_spring(f.kr, xr, damp, f.mur * bound, fr);
  }
}

// What one contact exerts: on body i the force `force` (N) and the torque torque_i (N m), on
// body j -force and torque_j.
struct Outcome {
  double force[3], torque_i[3], torque_j[3];
};

// The whole contact between body i and body j (a wall: rad_j = 0, w_j = 0): unit normal n from
// j to i, overlap delta (m), effective radius reff (m), radii rad_i, rad_j (m), the lever arms
// lever_i, lever_j (m) of the tangential force's torques, relative velocity vrel = v_i - v_j
// (m/s), angular velocities w_i, w_j (rad/s); history as in friction_forces (nullptr where the
// law has no friction).
inline void contact_outcome(const ContactLaw &law, const double n[3], double delta, double reff,
                            double rad_i, double rad_j, double lever_i, double lever_j,
                            const double vrel[3], const double w_i[3], const double w_j[3],
                            double dt, bool advance, double *history, Outcome &out)
{
  const double vn = dot(vrel, n);
  const double fn = normal_force(law.normal, reff, delta, -vn);
  for (int c = 0; c < 3; c++) {
    out.force[c] = fn * n[c];
    out.torque_i[c] = out.torque_j[c] = 0.0;
  }
  if (!law.friction.any() || history == nullptr) return;
  double wr[3], spin[3], vt[3], relrot[3], vr[3], fs[3], fr[3], t[3];
  for (int c = 0; c < 3; c++) {
    wr[c] = rad_i * w_i[c] + rad_j * w_j[c];
    relrot[c] = w_i[c] - w_j[c];
  }
  cross(wr, n, spin);
  for (int c = 0; c < 3; c++) vt[c] = vrel[c] - vn * n[c] - spin[c];
  cross(relrot, n, vr);
  for (int c = 0; c < 3; c++) vr[c] *= reff;
  friction_forces(law, fn, n, delta, reff, vt, vr, dt, advance, history, fs, fr);
  cross(n, fs, t);
  for (int c = 0; c < 3; c++) {
    out.force[c] += fs[c];
    out.torque_i[c] = -lever_i * t[c];
    out.torque_j[c] = -lever_j * t[c];
  }
  if (law.friction.rolling) {
    cross(n, fr, t);
    for (int c = 0; c < 3; c++) {
      out.torque_i[c] += reff * t[c];
      out.torque_j[c] -= reff * t[c];
    }
  }
}

// The contact histories of each owned atom: up to `slots` contacts, each named by a key (the
// partner's atom ID, or a wall's number) and holding NHISTORY doubles. Contacts not seen during
// a step are forgotten at its end (the bodies parted).
class HistoryStore {
 public:
  explicit HistoryStore(int nslots) : slots(nslots) {}
  HistoryStore(const HistoryStore &) = delete;
  HistoryStore &operator=(const HistoryStore &) = delete;

  void destroy(LAMMPS_NS::Memory *memory)
  {
    memory->destroy(count);
    memory->destroy(keys);
    memory->destroy(values);
    memory->destroy(seen);
    nmax = 0;
  }

  void grow(LAMMPS_NS::Memory *memory, int n)
  {
    if (n <= nmax) return;
    memory->grow(count, n, "jc:history_count");
    memory->grow(keys, n * slots, "jc:history_keys");
    memory->grow(values, n * slots * NHISTORY, "jc:history_values");
    memory->grow(seen, n * slots, "jc:history_seen");
    for (int i = nmax; i < n; i++) count[i] = 0;
    nmax = n;
  }

  void clear(int i) { count[i] = 0; }

  void copy(int from, int to)
  {
    count[to] = count[from];
    for (int s = 0; s < count[from]; s++) {
      keys[(LAMMPS_NS::bigint) to * slots + s] = keys[(LAMMPS_NS::bigint) from * slots + s];
      seen[(LAMMPS_NS::bigint) to * slots + s] = seen[(LAMMPS_NS::bigint) from * slots + s];
      std::memcpy(value(to, s), value(from, s), sizeof(double) * NHISTORY);
    }
  }

  // The history of atom i's contact `key`, created (zero) where new, and marked seen; nullptr
  // where atom i already has `slots` other contacts.
  double *find(int i, LAMMPS_NS::tagint key)
  {
    const LAMMPS_NS::bigint base = (LAMMPS_NS::bigint) i * slots;
    for (int s = 0; s < count[i]; s++)
      if (keys[base + s] == key) {
        seen[base + s] = 1;
        return value(i, s);
      }
    if (count[i] == slots) return nullptr;
    const int s = count[i]++;
    keys[base + s] = key;
    seen[base + s] = 1;
    double *h = value(i, s);
    for (int k = 0; k < NHISTORY; k++) h[k] = 0.0;
    return h;
  }

  void begin(int nlocal)
  {
    for (int i = 0; i < nlocal; i++)
      for (int s = 0; s < count[i]; s++) seen[(LAMMPS_NS::bigint) i * slots + s] = 0;
  }

  // Forgets every contact not seen since `begin`.
  void end(int nlocal)
  {
    for (int i = 0; i < nlocal; i++) {
      int kept = 0;
      const LAMMPS_NS::bigint base = (LAMMPS_NS::bigint) i * slots;
      for (int s = 0; s < count[i]; s++) {
        if (!seen[base + s]) continue;
        if (kept != s) {
          keys[base + kept] = keys[base + s];
          seen[base + kept] = 1;
          std::memcpy(value(i, kept), value(i, s), sizeof(double) * NHISTORY);
        }
        kept++;
      }
      count[i] = kept;
    }
  }

  // The doubles atom i's histories take in an exchange buffer, and their packing: the count,
  // then each contact's key (as a double, exact below 2^53) and values.
  int size_one() const { return 1 + slots * (1 + NHISTORY); }

  // Bytes held for `n` atoms.
  double memory_usage(int n) const
  {
    return (double) n * (sizeof(int) + slots * (sizeof(LAMMPS_NS::tagint) + 1 + sizeof(double) * NHISTORY));
  }

  int pack(int i, double *buf) const
  {
    int m = 0;
    buf[m++] = count[i];
    for (int s = 0; s < count[i]; s++) {
      buf[m++] = (double) keys[(LAMMPS_NS::bigint) i * slots + s];
      for (int k = 0; k < NHISTORY; k++) buf[m++] = value(i, s)[k];
    }
    return m;
  }

  int unpack(int i, const double *buf)
  {
    int m = 0;
    count[i] = (int) buf[m++];
    for (int s = 0; s < count[i]; s++) {
      keys[(LAMMPS_NS::bigint) i * slots + s] = (LAMMPS_NS::tagint) buf[m++];
      seen[(LAMMPS_NS::bigint) i * slots + s] = 1;
      for (int k = 0; k < NHISTORY; k++) value(i, s)[k] = buf[m++];
    }
    return m;
  }

  const int slots;

 private:
  double *value(int i, int s) const
  {
    return values + ((LAMMPS_NS::bigint) i * slots + s) * NHISTORY;
  }
  int nmax = 0;
  int *count = nullptr;
  LAMMPS_NS::tagint *keys = nullptr;
  double *values = nullptr;
  unsigned char *seen = nullptr;
};

}    // namespace JaxContact

#endif
