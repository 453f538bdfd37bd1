/* jaxcontact LAMMPS plugin: the base of the wall fixes jc/wall/powerlaw and jc/wall/region: one
   contact law, the per-atom contact histories its friction keeps, and the force and torque of
   one sphere-wall contact.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_FIX_JC_WALL_H
#define JC_FIX_JC_WALL_H

#include "fix.h"

#include "jc_friction.h"

namespace LAMMPS_NS {

class FixJCWall : public Fix {
 public:
  FixJCWall(class LAMMPS *, int, char **);
  ~FixJCWall() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void min_setup(int) override;
  void min_post_force(int) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;

 protected:
  JaxContact::ContactLaw law;
  JaxContact::HistoryStore *store;    // nullptr without friction
  const char *style_name;

  // Reads the normal law at arg[3] and the friction keywords after it; returns the index of the
  // first other word.
  int parse_law(int narg, char **arg);
  // Reads trailing keywords (friction, limit_damping) from arg[at] to the end.
  void parse_tail(int narg, char **arg, int at);
  // Creates the histories (nslots contacts per atom) where the law has friction.
  void keep_histories(int nslots);
  // The force and torque on atom i of its wall contact `key`: unit normal n (from the wall to
  // the sphere), overlap delta (m), effective radius reff (m); the wall is at rest.
  void touch(int i, const double n[3], double delta, double reff, tagint key, bool advance);
};

}    // namespace LAMMPS_NS

#endif
