/* jaxcontact LAMMPS plugin: fix jc/wall/region, the power-law normal force, with optional
   friction, between spheres and the walls of a region (a hopper, a funnel, a drum).

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_FIX_JC_WALL_REGION_H
#define JC_FIX_JC_WALL_REGION_H

#include "fix_jc_wall.h"

namespace LAMMPS_NS {

class FixJCWallRegion : public FixJCWall {
 public:
  FixJCWallRegion(class LAMMPS *, int, char **);
  ~FixJCWallRegion() override;
  void init() override;
  void post_force(int) override;

 protected:
  char *region_id;
  class Region *region;
};

}    // namespace LAMMPS_NS

#endif
