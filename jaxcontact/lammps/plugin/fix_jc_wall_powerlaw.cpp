/* jaxcontact LAMMPS plugin: fix jc/wall/powerlaw.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax (units si):

     fix ID group jc/wall/powerlaw K alpha C beta gamma [friction] wallstyle lo hi [friction]
     fix ID group jc/wall/powerlaw hertz Estar C beta gamma [friction] wallstyle lo hi [friction]

   wallstyle = xplane, yplane or zplane; lo, hi = the positions (m) of the lower and upper flat
   walls normal to that axis, or NULL for none. A sphere of the group of radius R at distance d
   from a wall overlaps it by delta = R - d > 0 and feels the normal force
   F = K delta^alpha + C delta^beta sign(v)|v|^gamma away from the wall (v = d(delta)/dt, m/s):
   K in N m^-alpha, C in N m^-beta (m/s)^-gamma. With `hertz Estar`, K is Hertz's
   4/3 Estar sqrt(R) for each sphere's own radius R (Estar in Pa, alpha = 3/2), so that spheres of
   any size share the fix. friction = the keywords of pair style jc/powerlaw (tangential ...,
   rolling sds ..., limit_damping; see jc_friction.h), with R* = R and the lever arm R of
   LAMMPS's fix wall/gran. The walls do not move. Each sphere keeps one history per wall.
*/

#include "fix_jc_wall_powerlaw.h"

#include "atom.h"
#include "error.h"
#include "update.h"
#include "utils.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

FixJCWallPowerLaw::FixJCWallPowerLaw(LAMMPS *lmp, int narg, char **arg) : FixJCWall(lmp, narg, arg)
{
  if (narg < 11)
    error->all(FLERR,
               "Illegal fix jc/wall/powerlaw command: fix ID group jc/wall/powerlaw K alpha C beta "
               "gamma [friction] xplane|yplane|zplane lo hi [friction] [limit_damping]");
  int at = parse_law(narg, arg);
  if (at + 3 > narg) error->all(FLERR, "Fix jc/wall/powerlaw: expected wallstyle lo hi");

  if (strcmp(arg[at], "xplane") == 0) dim = 0;
  else if (strcmp(arg[at], "yplane") == 0) dim = 1;
  else if (strcmp(arg[at], "zplane") == 0) dim = 2;
  else error->all(FLERR, std::string("Fix jc/wall/powerlaw: unknown wall style ") + arg[at]);

  has_lo = strcmp(arg[at + 1], "NULL") != 0;
  has_hi = strcmp(arg[at + 2], "NULL") != 0;
  lo = has_lo ? utils::numeric(FLERR, arg[at + 1], false, lmp) : 0.0;
  hi = has_hi ? utils::numeric(FLERR, arg[at + 2], false, lmp) : 0.0;
  if (!has_lo && !has_hi) error->all(FLERR, "Fix jc/wall/powerlaw: give lo, hi or both");
  if (has_lo && has_hi && lo >= hi) error->all(FLERR, "Fix jc/wall/powerlaw: needs lo < hi");
  parse_tail(narg, arg, at + 3);
  keep_histories(2);
}

/* ---------------------------------------------------------------------- */

void FixJCWallPowerLaw::post_force(int /*vflag*/)
{
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const bool advance = update->setupflag == 0;
  if (store) store->begin(nlocal);

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double n[3] = {0.0, 0.0, 0.0};
    if (has_lo) {
      const double delta = radius[i] - (x[i][dim] - lo);
      n[dim] = 1.0;
      if (delta > 0.0) touch(i, n, delta, radius[i], 0, advance);
    }
    if (has_hi) {
      const double delta = radius[i] - (hi - x[i][dim]);
      n[dim] = -1.0;
      if (delta > 0.0) touch(i, n, delta, radius[i], 1, advance);
    }
  }
  if (store) store->end(nlocal);
}
