/* jaxcontact LAMMPS plugin: fix jc/wall/region.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax (units si):

     fix ID group jc/wall/region K alpha C beta gamma [friction] region regionID [friction]
     fix ID group jc/wall/region hertz Estar C beta gamma [friction] region regionID [friction]

   The walls are the surface of the region regionID, as for LAMMPS's fix wall/gran/region: a
   sphere of radius R inside it (outside for `side out`; a region with open faces counts every
   point as inside) at distance d < R from a wall overlaps it by delta = R - d and feels the
   normal force of fix jc/wall/powerlaw along the wall's normal,
   with the friction keywords of pair style jc/powerlaw. The effective radius is R where the wall
   is flat, else R Rw / (R + Rw) with the region's curvature radius Rw at the contact point (as
   fix wall/gran/region takes it); the torques' lever arm is R. Each sphere keeps one history per
   wall of the region it touches. The region must not move or change shape.
*/

#include "fix_jc_wall_region.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "region.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

FixJCWallRegion::FixJCWallRegion(LAMMPS *lmp, int narg, char **arg) :
    FixJCWall(lmp, narg, arg), region_id(nullptr), region(nullptr)
{
  if (narg < 10)
    error->all(FLERR,
               "Illegal fix jc/wall/region command: fix ID group jc/wall/region K alpha C beta "
               "gamma [friction] region regionID [friction] [limit_damping]");
  int at = parse_law(narg, arg);
  if (at + 2 > narg || strcmp(arg[at], "region") != 0)
    error->all(FLERR, "Fix jc/wall/region: expected `region regionID` after the contact law");
  region_id = utils::strdup(arg[at + 1]);
  region = domain->get_region_by_id(region_id);
  if (!region) error->all(FLERR, "Fix jc/wall/region: no region {}", region_id);
  parse_tail(narg, arg, at + 2);
  keep_histories(region->tmax > 0 ? region->tmax : 1);
}

FixJCWallRegion::~FixJCWallRegion()
{
  delete[] region_id;
}

/* ---------------------------------------------------------------------- */

void FixJCWallRegion::init()
{
  FixJCWall::init();
  region = domain->get_region_by_id(region_id);
  if (!region) error->all(FLERR, "Fix jc/wall/region: region {} no longer exists", region_id);
  if (region->dynamic || region->varshape)
    error->all(FLERR, "Fix jc/wall/region: region {} moves or changes shape; only fixed walls are "
               "supported", region_id);
  if (store && region->tmax > store->slots)
    error->all(FLERR, "Fix jc/wall/region: region {} changed since the fix was defined", region_id);
}

/* ---------------------------------------------------------------------- */

void FixJCWallRegion::post_force(int /*vflag*/)
{
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const bool advance = update->setupflag == 0;
  if (store) store->begin(nlocal);
  region->prematch();

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (!region->match(x[i][0], x[i][1], x[i][2])) continue;
    const int nc = region->surface(x[i][0], x[i][1], x[i][2], radius[i]);
    for (int m = 0; m < nc; m++) {
      const Region::Contact &c = region->contact[m];
      if (!(c.r > 0.0) || c.r >= radius[i]) continue;
      const double n[3] = {c.delx / c.r, c.dely / c.r, c.delz / c.r};    // from the wall
      const double reff = c.radius == 0.0 ? radius[i] : radius[i] * c.radius / (radius[i] + c.radius);
      touch(i, n, radius[i] - c.r, reff, c.iwall, advance);
    }
  }
  if (store) store->end(nlocal);
}
