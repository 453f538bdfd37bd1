/* jaxcontact LAMMPS plugin: fix jc/history, the per-atom contact histories of pair style
   jc/powerlaw with friction (created by the pair style; not for input scripts).

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_FIX_JC_HISTORY_H
#define JC_FIX_JC_HISTORY_H

#include "fix.h"

#include "jc_friction.h"

namespace LAMMPS_NS {

// Holds a HistoryStore whose rows follow the atoms: grown with the atom arrays, copied when
// atoms are sorted or deleted, cleared for new atoms, and sent along when atoms change rank.
class FixJCHistory : public Fix {
 public:
  FixJCHistory(class LAMMPS *, int, char **);
  ~FixJCHistory() override;
  int setmask() override { return 0; }
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;

  JaxContact::HistoryStore store;
};

}    // namespace LAMMPS_NS

#endif
