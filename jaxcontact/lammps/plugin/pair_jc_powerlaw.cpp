/* jaxcontact LAMMPS plugin: pair style jc/powerlaw.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax (units si):

     pair_style jc/powerlaw [contacts N]
     pair_coeff I J K alpha C beta gamma [friction...] [limit_damping] [cutoff Rc]
     pair_coeff I J hertz Estar C beta gamma [friction...] [limit_damping] [cutoff Rc]

   friction = tangential linear_history kt xt mu, tangential mindlin kt xt mu,
   tangential linear_nohistory 0 0 (none, the default), rolling sds kr gr mur: see jc_friction.h.

   The normal force between two spheres i, j of radii Ri, Rj at centre distance r < Ri + Rj is
   F = K delta^alpha + C delta^beta sign(v)|v|^gamma along the line of centres, repulsive
   positive, with the overlap delta = Ri + Rj - r (m) and its rate v = d(delta)/dt (m/s). K is in
   N m^-alpha and C in N m^-beta (m/s)^-gamma, constant per type pair. With `hertz Estar`, K is
   instead Hertz's 4/3 Estar sqrt(R*) of each contact, R* = Ri Rj / (Ri + Rj) (Estar in Pa,
   alpha = 3/2), so that spheres of any size share a type (a polydisperse bed); C stays constant,
   as in jaxcontact's models. limit_damping clips F at 0
   where it would attract. Without friction keywords there is no tangential force, no torque and
   no contact history. With them, the tangential and rolling forces of LAMMPS's pair style
   granular act beside F, their Coulomb limits mu |F| and mur |F| seeing the whole normal force
   F; the torques' lever arms are Ri - delta/2 and Rj - delta/2 (as in pair granular). Each atom
   keeps the histories of up to N contacts at once (default 32; `contacts N` changes it) in an
   internal fix jc/history, which follows atoms across ranks; friction needs `newton off on`
   (pair off), so that each rank keeps its own atoms' histories, and the histories are not
   written to restart files. Every type pair needs its own pair_coeff (no mixing). The neighbour cutoff of a type pair is the sum
   of the two types' largest radii (those present, and those fix pour or fix deposit will insert),
   or Rc (m) if that is larger. Needs atom_style sphere and comm_modify vel yes.
*/

#include "pair_jc_powerlaw.h"

#include "fix_jc_history.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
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
  nslots = 32;
  history = nullptr;
}

/* ---------------------------------------------------------------------- */

PairJCPowerLaw::~PairJCPowerLaw()
{
  if (!history_id.empty() && modify->get_fix_by_id(history_id)) modify->delete_fix(history_id);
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
      coeffs[i][j] = JaxContact::ContactLaw();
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
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  int *type = atom->type;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double dt = update->dt;
  const bool advance = update->setupflag == 0;    // histories stand still during setup
  JaxContact::HistoryStore *store = history ? &history->store : nullptr;
  if (store) store->begin(nlocal);

  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  const double still[3] = {0.0, 0.0, 0.0};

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

      const JaxContact::ContactLaw &law = coeffs[itype][type[j]];
      const double r = std::sqrt(rsq);
      const double n[3] = {delx / r, dely / r, delz / r};    // from j to i
      const double delta = radsum - r;
      const double reff = radius[i] * radius[j] / radsum;
      const double vrel[3] = {v[i][0] - v[j][0], v[i][1] - v[j][1], v[i][2] - v[j][2]};
      double *h = nullptr;
      if (store && law.friction.any()) {
        h = store->find(i, tag[j]);
        if (!h) too_many_contacts(tag[i]);
      }
      const bool spin = h != nullptr;
      JaxContact::Outcome out;
      JaxContact::contact_outcome(law, n, delta, reff, radius[i], radius[j],
                                  radius[i] - 0.5 * delta, radius[j] - 0.5 * delta, vrel,
                                  spin ? omega[i] : still, spin ? omega[j] : still, dt, advance, h,
                                  out);
      if (h && j < nlocal) {
        // j's view of the same contact: the tangential displacement reversed, the rolling one not.
        double *hj = store->find(j, tag[i]);
        if (!hj) too_many_contacts(tag[j]);
        for (int k = 0; k < 3; k++) hj[k] = -h[k];
        for (int k = 3; k < JaxContact::NHISTORY; k++) hj[k] = h[k];
      }

      for (int c = 0; c < 3; c++) f[i][c] += out.force[c];
      if (spin)
        for (int c = 0; c < 3; c++) torque[i][c] += out.torque_i[c];
      if (newton_pair || j < nlocal) {
        for (int c = 0; c < 3; c++) f[j][c] -= out.force[c];
        if (spin)
          for (int c = 0; c < 3; c++) torque[j][c] += out.torque_j[c];
      }
      if (evflag)
        ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, out.force[0], out.force[1],
                     out.force[2], delx, dely, delz);
    }
  }
  if (store) store->end(nlocal);
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::too_many_contacts(tagint id)
{
  error->one(FLERR,
             "Pair style jc/powerlaw: atom {} touches more than {} others at once; raise the "
             "limit with pair_style jc/powerlaw contacts N",
             id, nslots);
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::settings(int narg, char **arg)
{
  if (narg == 2 && strcmp(arg[0], "contacts") == 0) {
    nslots = utils::inumeric(FLERR, arg[1], false, lmp);
    if (nslots < 1) error->all(FLERR, "Pair style jc/powerlaw: contacts N needs N >= 1");
  } else if (narg != 0) {
    error->all(FLERR,
               "Pair style jc/powerlaw takes only `contacts N` (give limit_damping and friction "
               "in pair_coeff)");
  }
}

/* ---------------------------------------------------------------------- */

void PairJCPowerLaw::coeff(int narg, char **arg)
{
  if (narg < 7)
    error->all(FLERR,
               "Incorrect args for pair coefficients: pair_coeff I J K alpha C beta gamma "
               "[friction] [limit_damping] [cutoff Rc], or pair_coeff I J hertz Estar C beta "
               "gamma ...");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  JaxContact::ContactLaw law;
  std::string problem;
  int iarg = JaxContact::parse_normal(narg, arg, 2, law.normal, problem);
  if (iarg > 0) iarg = JaxContact::parse_friction(narg, arg, iarg, law, problem);
  if (iarg < 0) error->all(FLERR, "Pair style jc/powerlaw: " + problem);
  double cutone = -1.0;
  for (; iarg < narg; iarg++) {
    if (strcmp(arg[iarg], "cutoff") == 0 && iarg + 1 < narg) {
      cutone = utils::numeric(FLERR, arg[++iarg], false, lmp);
    } else {
      error->all(FLERR, std::string("Unknown pair_coeff keyword for jc/powerlaw: ") + arg[iarg]);
    }
  }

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

  bool friction = false;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j] && coeffs[i][j].friction.any()) friction = true;
  if (friction) {
    if (!atom->omega_flag || !atom->torque_flag)
      error->all(FLERR, "Pair style jc/powerlaw with friction needs atom_style sphere");
    if (force->newton_pair)
      error->all(FLERR,
                 "Pair style jc/powerlaw with friction needs `newton off on` (each rank keeps its "
                 "own atoms' contact histories)");
    if (history_id.empty()) history_id = "JC_HISTORY_" + std::to_string(instance_me);
    history = dynamic_cast<FixJCHistory *>(modify->get_fix_by_id(history_id));
    if (!history) {
      history = dynamic_cast<FixJCHistory *>(
          modify->add_fix(history_id + " all jc/history " + std::to_string(nslots)));
      if (!history) error->all(FLERR, "Pair style jc/powerlaw could not create its history fix");
    } else if (history->store.slots != nslots) {
      error->all(FLERR, "Pair style jc/powerlaw: contacts N cannot change once a run has begun");
    }
  }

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
