/* jaxcontact LAMMPS plugin: fix jc/history.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only

   Syntax: fix ID all jc/history nslots (created by pair style jc/powerlaw).
*/

#include "fix_jc_history.h"

#include "atom.h"
#include "error.h"
#include "utils.h"

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

FixJCHistory::FixJCHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), store(narg == 4 ? utils::inumeric(FLERR, arg[3], false, lmp) : 0)
{
  if (narg != 4 || store.slots < 1)
    error->all(FLERR, "Fix jc/history is created by pair style jc/powerlaw: fix ID all jc/history N");
  create_attribute = 1;
  maxexchange = store.size_one();
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
}

FixJCHistory::~FixJCHistory()
{
  atom->delete_callback(id, Atom::GROW);
  store.destroy(memory);
}

void FixJCHistory::grow_arrays(int nmax)
{
  store.grow(memory, nmax);
}

void FixJCHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  store.copy(i, j);
}

void FixJCHistory::set_arrays(int i)
{
  store.clear(i);
}

int FixJCHistory::pack_exchange(int i, double *buf)
{
  return store.pack(i, buf);
}

int FixJCHistory::unpack_exchange(int nlocal, double *buf)
{
  return store.unpack(nlocal, buf);
}

double FixJCHistory::memory_usage()
{
  return store.memory_usage(atom->nmax);
}
