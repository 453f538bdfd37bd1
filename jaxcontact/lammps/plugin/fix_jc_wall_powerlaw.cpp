/* jaxcontact LAMMPS plugin: fix jc/wall/powerlaw.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax (units si):

     fix ID group jc/wall/powerlaw K alpha C beta gamma wallstyle lo hi [limit_damping]
     fix ID group jc/wall/powerlaw hertz Estar C beta gamma wallstyle lo hi [limit_damping]

   wallstyle = xplane, yplane or zplane; lo, hi = the positions (m) of the lower and upper flat
   walls normal to that axis, or NULL for none. A sphere of the group of radius R at distance d
   from a wall overlaps it by delta = R - d > 0 and feels the normal force
   F = K delta^alpha + C delta^beta sign(v)|v|^gamma away from the wall (v = d(delta)/dt, m/s):
   K in N m^-alpha, C in N m^-beta (m/s)^-gamma. With `hertz Estar`, K is Hertz's
   4/3 Estar sqrt(R) for each sphere's own radius R (Estar in Pa, alpha = 3/2), so that spheres of
   any size share the fix. limit_damping clips F at 0 where it would
   attract. The walls do not move; there is no tangential force and no contact history.
*/

#include "fix_jc_wall_powerlaw.h"

#include "atom.h"
#include "error.h"
#include "utils.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixJCWallPowerLaw::FixJCWallPowerLaw(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (narg < 11 || narg > 12)
    error->all(FLERR,
               "Illegal fix jc/wall/powerlaw command: fix ID group jc/wall/powerlaw K alpha C beta "
               "gamma xplane|yplane|zplane lo hi [limit_damping]");
  dynamic_group_allow = 1;

  if (strcmp(arg[3], "hertz") == 0) {
    law.hertz_modulus = utils::numeric(FLERR, arg[4], false, lmp);
    law.alpha = 1.5;
  } else {
    law.K = utils::numeric(FLERR, arg[3], false, lmp);
    law.alpha = utils::numeric(FLERR, arg[4], false, lmp);
  }
  law.C = utils::numeric(FLERR, arg[5], false, lmp);
  law.beta = utils::numeric(FLERR, arg[6], false, lmp);
  law.gamma = utils::numeric(FLERR, arg[7], false, lmp);
  const std::string problem = JaxContact::check(law);
  if (!problem.empty()) error->all(FLERR, "Fix jc/wall/powerlaw: " + problem);

  if (strcmp(arg[8], "xplane") == 0) dim = 0;
  else if (strcmp(arg[8], "yplane") == 0) dim = 1;
  else if (strcmp(arg[8], "zplane") == 0) dim = 2;
  else error->all(FLERR, std::string("Fix jc/wall/powerlaw: unknown wall style ") + arg[8]);

  has_lo = strcmp(arg[9], "NULL") != 0;
  has_hi = strcmp(arg[10], "NULL") != 0;
  lo = has_lo ? utils::numeric(FLERR, arg[9], false, lmp) : 0.0;
  hi = has_hi ? utils::numeric(FLERR, arg[10], false, lmp) : 0.0;
  if (!has_lo && !has_hi) error->all(FLERR, "Fix jc/wall/powerlaw: give lo, hi or both");
  if (has_lo && has_hi && lo >= hi) error->all(FLERR, "Fix jc/wall/powerlaw: needs lo < hi");

  if (narg == 12) {
    if (strcmp(arg[11], "limit_damping") != 0)
      error->all(FLERR, std::string("Fix jc/wall/powerlaw: unknown keyword ") + arg[11]);
    law.limit_damping = 1;
  }
}

/* ---------------------------------------------------------------------- */

int FixJCWallPowerLaw::setmask()
{
  return POST_FORCE | MIN_POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::init()
{
  if (!atom->radius_flag)
    error->all(FLERR, "Fix jc/wall/powerlaw needs per-atom radii: use atom_style sphere");
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::min_setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::min_post_force(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::post_force(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double *radius = atom->radius;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (has_lo) {
      const double delta = radius[i] - (x[i][dim] - lo);
      if (delta > 0.0) f[i][dim] += JaxContact::normal_force(law, radius[i], delta, -v[i][dim]);
    }
    if (has_hi) {
      const double delta = radius[i] - (hi - x[i][dim]);
      if (delta > 0.0) f[i][dim] -= JaxContact::normal_force(law, radius[i], delta, v[i][dim]);
    }
  }
}
