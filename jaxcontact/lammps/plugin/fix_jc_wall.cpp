/* jaxcontact LAMMPS plugin: the base of the wall fixes.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#include "fix_jc_wall.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "update.h"

#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixJCWall::FixJCWall(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), store(nullptr), style_name(arg[2])
{
  dynamic_group_allow = 1;
}

FixJCWall::~FixJCWall()
{
  if (store) {
    atom->delete_callback(id, Atom::GROW);
    store->destroy(memory);
    delete store;
  }
}

int FixJCWall::parse_law(int narg, char **arg)
{
  std::string problem;
  int at = JaxContact::parse_normal(narg, arg, 3, law.normal, problem);
  if (at > 0) at = JaxContact::parse_friction(narg, arg, at, law, problem);
  if (at < 0) error->all(FLERR, std::string("Fix ") + style_name + ": " + problem);
  return at;
}

void FixJCWall::parse_tail(int narg, char **arg, int at)
{
  std::string problem;
  const int end = JaxContact::parse_friction(narg, arg, at, law, problem);
  if (end < 0) error->all(FLERR, std::string("Fix ") + style_name + ": " + problem);
  if (end < narg)
    error->all(FLERR, std::string("Fix ") + style_name + ": unknown keyword " + arg[end]);
}

void FixJCWall::keep_histories(int nslots)
{
  if (!law.friction.any()) return;
  store = new JaxContact::HistoryStore(nslots);
  create_attribute = 1;
  maxexchange = store->size_one();
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
}

int FixJCWall::setmask()
{
  return POST_FORCE | MIN_POST_FORCE;
}

void FixJCWall::init()
{
  if (!atom->radius_flag)
    error->all(FLERR, std::string("Fix ") + style_name + " needs per-atom radii: use atom_style sphere");
  if (store && (!atom->omega_flag || !atom->torque_flag))
    error->all(FLERR, std::string("Fix ") + style_name + " with friction needs atom_style sphere");
}

void FixJCWall::setup(int vflag)
{
  post_force(vflag);
}

void FixJCWall::min_setup(int vflag)
{
  post_force(vflag);
}

void FixJCWall::min_post_force(int vflag)
{
  post_force(vflag);
}

void FixJCWall::grow_arrays(int nmax)
{
  if (store) store->grow(memory, nmax);
}

void FixJCWall::copy_arrays(int i, int j, int /*delflag*/)
{
  if (store) store->copy(i, j);
}

void FixJCWall::set_arrays(int i)
{
  if (store) store->clear(i);
}

int FixJCWall::pack_exchange(int i, double *buf)
{
  return store ? store->pack(i, buf) : 0;
}

int FixJCWall::unpack_exchange(int nlocal, double *buf)
{
  return store ? store->unpack(nlocal, buf) : 0;
}

double FixJCWall::memory_usage()
{
  return store ? store->memory_usage(atom->nmax) : 0.0;
}

void FixJCWall::touch(int i, const double n[3], double delta, double reff, tagint key, bool advance)
{
  double *h = nullptr;
  if (store) {
    h = store->find(i, key);
    if (!h)
      error->one(FLERR, "Fix {}: atom {} touches more than {} walls at once", style_name,
                 atom->tag[i], store->slots);
  }
  const double still[3] = {0.0, 0.0, 0.0};
  const double radius = atom->radius[i];
  JaxContact::Outcome out;
  JaxContact::contact_outcome(law, n, delta, reff, radius, 0.0, radius, 0.0, atom->v[i],
                              h ? atom->omega[i] : still, still, update->dt, advance, h, out);
  double *f = atom->f[i];
  for (int c = 0; c < 3; c++) f[c] += out.force[c];
  if (h) {
    double *t = atom->torque[i];
    for (int c = 0; c < 3; c++) t[c] += out.torque_i[c];
  }
}
