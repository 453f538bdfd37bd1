/* jaxcontact LAMMPS plugin: the power-law normal contact force shared by the pair style
   jc/powerlaw and the wall fix jc/wall/powerlaw.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   It is compiled against, and linked with, LAMMPS (https://www.lammps.org), which is distributed
   under the GNU General Public License version 2; this folder is therefore under the same
   licence. The rest of jaxcontact is MIT-licensed.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_POWERLAW_H
#define JC_POWERLAW_H

#include <cmath>
#include <string>

namespace JaxContact {

// The coefficients of F = K delta^alpha + C delta^beta sign(v) |v|^gamma (repulsive positive),
// in SI units under `units si`: K in N m^-alpha, C in N m^-beta (m/s)^-gamma, exponents
// dimensionless. Where hertz_modulus E* (Pa) is > 0, K is Hertz's 4/3 E* sqrt(R*) of each contact,
// from its own effective radius R* (m), and alpha = 3/2: spheres of any size then share a type.
// limit_damping clips F at 0 where it would attract.
struct PowerLaw {
  double K = 0.0, alpha = 1.5, C = 0.0, beta = 1.0, gamma = 1.0;
  double hertz_modulus = 0.0;
  int limit_damping = 0;
};

// x^p for x >= 0, exact and fast for the common exponents. x^0 = 1 (also at x = 0: a dashpot
// with beta = 0 acts from first touch), 0^p = 0 for p > 0.
inline double power(double x, double p)
{
  if (p == 0.0) return 1.0;
  if (p == 1.0) return x;
  if (p == 1.5) return x * std::sqrt(x);
  if (p == 0.5) return std::sqrt(x);
  if (p == 2.0) return x * x;
  if (p == 0.25) return std::sqrt(std::sqrt(x));
  return std::pow(x, p);
}

// K (N m^-alpha) of a contact of effective radius reff (m): the constant K, or Hertz's.
inline double stiffness(const PowerLaw &c, double reff)
{
  return c.hertz_modulus > 0.0 ? 4.0 / 3.0 * c.hertz_modulus * std::sqrt(reff) : c.K;
}

// The normal force (N, repulsive positive) at overlap delta > 0 (m) and overlap rate
// rate = d(delta)/dt (m/s, positive while the bodies approach), for a contact of effective
// radius reff (m). sign(v)|v|^gamma is 0 at v = 0.
inline double normal_force(const PowerLaw &c, double reff, double delta, double rate)
{
  double f = stiffness(c, reff) * power(delta, c.alpha);
  if (c.C != 0.0 && rate != 0.0) {
    const double damp = c.C * power(delta, c.beta) * power(std::fabs(rate), c.gamma);
    f += rate > 0.0 ? damp : -damp;
  }
  if (c.limit_damping && f < 0.0) f = 0.0;
  return f;
}

// An empty string if the coefficients are valid, else what is wrong with them.
inline std::string check(const PowerLaw &c)
{
  if (c.hertz_modulus != 0.0) {
    if (!(c.hertz_modulus > 0.0 && std::isfinite(c.hertz_modulus)))
      return "the Hertz modulus E* must be a finite number > 0";
    if (c.alpha != 1.5) return "a Hertz spring has alpha = 1.5";
  } else if (!(c.K > 0.0 && std::isfinite(c.K)))
    return "K must be a finite number > 0";
  if (!(c.alpha > 0.0 && std::isfinite(c.alpha))) return "alpha must be a finite number > 0";
  if (!(c.C >= 0.0 && std::isfinite(c.C))) return "C must be a finite number >= 0";
  if (!(c.beta >= 0.0 && std::isfinite(c.beta))) return "beta must be a finite number >= 0";
  if (!(c.gamma > 0.0 && std::isfinite(c.gamma))) return "gamma must be a finite number > 0";
  return "";
}

}    // namespace JaxContact

#endif
