/* jaxcontact LAMMPS plugin: pair style jc/powerlaw.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax (units si):

     pair_style jc/powerlaw
     pair_coeff I J K alpha C beta gamma [limit_damping] [cutoff Rc]
     pair_coeff I J hertz Estar C beta gamma [limit_damping] [cutoff Rc]

   The normal force between two spheres i, j of radii Ri, Rj at centre distance r < Ri + Rj is
   F = K delta^alpha + C delta^beta sign(v)|v|^gamma along the line of centres, repulsive
   positive, with the overlap delta = Ri + Rj - r (m) and its rate v = d(delta)/dt (m/s). K is in
   N m^-alpha and C in N m^-beta (m/s)^-gamma, constant per type pair. With `hertz Estar`, K is
   instead Hertz's 4/3 Estar sqrt(R*) of each contact, R* = Ri Rj / (Ri + Rj) (Estar in Pa,
   alpha = 3/2), so that spheres of any size share a type (a polydisperse bed); C stays constant,
   as in jaxcontact's models. limit_damping clips F at 0
   where it would attract. There is no tangential force, no torque and no contact history. Every
   type pair needs its own pair_coeff (no mixing). The neighbour cutoff of a type pair is the sum
   of the two types' largest radii (those present, and those fix pour or fix deposit will insert),
   or Rc (m) if that is larger. Needs atom_style sphere and comm_modify vel yes.
*/

#include "pair_jc_powerlaw.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

PairJCPowerLaw::PairJCPowerLaw(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 0;
  restartinfo = 0;
  finitecutflag = 1;
  no_virial_fdotr_compute = 1;    // the virial is tallied pair by pair (ev_tally_xyz)
  coeffs = nullptr;
  cut = nullptr;
  onerad = nullptr;
  maxrad = nullptr;
}

/* ---------------------------------------------------------------------- */

PairJCPowerLaw::~PairJCPowerLaw()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(coeffs);
    memory->destroy(cut);
    delete[] onerad;
    delete[] maxrad;
  }
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(coeffs, n, n, "pair:coeffs");
  memory->create(cut, n, n, "pair:cut");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      setflag[i][j] = 0;
      cut[i][j] = -1.0;
      coeffs[i][j] = JaxContact::PowerLaw();
    }
  onerad = new double[n];
  maxrad = new double[n];
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double *radius = atom->radius;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = x[i][0] - x[j][0];
      const double dely = x[i][1] - x[j][1];
      const double delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum || rsq == 0.0) continue;

      const double r = std::sqrt(rsq);
      const double rinv = 1.0 / r;
      const double nx = delx * rinv, ny = dely * rinv, nz = delz * rinv;    // from j to i
      const double delta = radsum - r;
      // d(delta)/dt = -dr/dt = -(v_i - v_j).n
      const double rate =
          -((v[i][0] - v[j][0]) * nx + (v[i][1] - v[j][1]) * ny + (v[i][2] - v[j][2]) * nz);
      const double reff = radius[i] * radius[j] / radsum;
      const double fn = JaxContact::normal_force(coeffs[itype][type[j]], reff, delta, rate);

      const double fx = fn * nx, fy = fn * ny, fz = fn * nz;
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;
      if (newton_pair || j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
      }
      if (evflag) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::settings(int narg, char ** /*arg*/)
{
  if (narg != 0)
    error->all(FLERR,
               "Pair style jc/powerlaw takes no arguments (give limit_damping in pair_coeff)");
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::coeff(int narg, char **arg)
{
  if (narg < 7)
    error->all(FLERR,
               "Incorrect args for pair coefficients: pair_coeff I J K alpha C beta gamma "
               "[limit_damping] [cutoff Rc], or pair_coeff I J hertz Estar C beta gamma ...");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  JaxContact::PowerLaw law;
  if (strcmp(arg[2], "hertz") == 0) {
    law.hertz_modulus = utils::numeric(FLERR, arg[3], false, lmp);
    law.alpha = 1.5;
  } else {
    law.K = utils::numeric(FLERR, arg[2], false, lmp);
    law.alpha = utils::numeric(FLERR, arg[3], false, lmp);
  }
  law.C = utils::numeric(FLERR, arg[4], false, lmp);
  law.beta = utils::numeric(FLERR, arg[5], false, lmp);
  law.gamma = utils::numeric(FLERR, arg[6], false, lmp);
  double cutone = -1.0;
  for (int iarg = 7; iarg < narg; iarg++) {
    if (strcmp(arg[iarg], "limit_damping") == 0) {
      law.limit_damping = 1;
    } else if (strcmp(arg[iarg], "cutoff") == 0 && iarg + 1 < narg) {
      cutone = utils::numeric(FLERR, arg[++iarg], false, lmp);
    } else {
      error->all(FLERR, std::string("Unknown pair_coeff keyword for jc/powerlaw: ") + arg[iarg]);
    }
  }
  const std::string problem = JaxContact::check(law);
  if (!problem.empty()) error->all(FLERR, "Pair style jc/powerlaw: " + problem);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      coeffs[i][j] = law;
      cut[i][j] = cutone;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::init_style()
{
  if (!atom->radius_flag)
    error->all(FLERR, "Pair style jc/powerlaw needs per-atom radii: use atom_style sphere");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair style jc/powerlaw needs the ghost atoms' velocities: comm_modify vel yes");

  neighbor->add_request(this, NeighConst::REQ_SIZE);

  // The largest radius of each type: those of the atoms present, and those fix pour or fix
  // deposit will insert.
  const int ntypes = atom->ntypes;
  for (int t = 1; t <= ntypes; t++) onerad[t] = 0.0;
  for (const char *style : {"^pour", "^deposit"})
    for (auto *ifix : modify->get_fix_by_style(style))
      for (int t = 1; t <= ntypes; t++) {
        int itype = t;
        auto *rad = static_cast<double *>(ifix->extract("radius", itype));
        if (rad && *rad > onerad[t]) onerad[t] = *rad;
      }
  double *radius = atom->radius;
  int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++)
    if (radius[i] > onerad[type[i]]) onerad[type[i]] = radius[i];
  MPI_Allreduce(&onerad[1], &maxrad[1], ntypes, MPI_DOUBLE, MPI_MAX, world);
}

/* ---------------------------------------------------------------------- */

double PairJCPowerLaw::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR,
               "Pair style jc/powerlaw has no coefficients for types " + std::to_string(i) + " " +
                   std::to_string(j) + ": give pair_coeff " + std::to_string(i) + " " +
                   std::to_string(j) + " ... (there is no mixing)");
  coeffs[j][i] = coeffs[i][j];
  cut[j][i] = cut[i][j];
  double cutoff = maxrad[i] + maxrad[j];
  if (cut[i][j] > cutoff) cutoff = cut[i][j];
  return cutoff;
}
