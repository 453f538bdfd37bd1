/* jaxcontact LAMMPS plugin: fix jc/wall/powerlaw, the normal force
   F = K delta^alpha + C delta^beta sign(v) |v|^gamma, with optional friction, between spheres
   and flat walls.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_FIX_JC_WALL_POWERLAW_H
#define JC_FIX_JC_WALL_POWERLAW_H

#include "fix_jc_wall.h"

namespace LAMMPS_NS {

class FixJCWallPowerLaw : public FixJCWall {
 public:
  FixJCWallPowerLaw(class LAMMPS *, int, char **);
  void post_force(int) override;

 protected:
  int dim;                // 0, 1, 2 for xplane, yplane, zplane
  int has_lo, has_hi;     // which of the two walls exist
  double lo, hi;          // their positions, m
};

}    // namespace LAMMPS_NS

#endif
