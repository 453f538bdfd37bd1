/* jaxcontact LAMMPS plugin: registers pair style jc/powerlaw and fixes jc/wall/powerlaw,
   jc/wall/region and jc/history.
   Load it with `plugin load /path/to/jcplugin.so` (LAMMPS built with the PLUGIN package).

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#include "lammps.h"

#include "fix_jc_history.h"
#include "fix_jc_wall_powerlaw.h"
#include "fix_jc_wall_region.h"
#include "pair_jc_powerlaw.h"

#if __has_include("lammpsplugin.h")
#include "lammpsplugin.h"
#else
// The plugin record of LAMMPS's src/PLUGIN/lammpsplugin.h (the pip wheel does not ship that
// header): the layout the PLUGIN package reads, unchanged since LAMMPS 2021.
extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
}
#endif

using namespace LAMMPS_NS;

static Pair *pair_jc_powerlaw_creator(LAMMPS *lmp)
{
  return new PairJCPowerLaw(lmp);
}

static Fix *fix_jc_wall_powerlaw_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixJCWallPowerLaw(lmp, argc, argv);
}

static Fix *fix_jc_history_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixJCHistory(lmp, argc, argv);
}

static Fix *fix_jc_wall_region_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixJCWallRegion(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;

  // The loader compares this with the running LAMMPS's version: the plugin is built against it.
  plugin.version = static_cast<LAMMPS *>(lmp)->version;
  plugin.author = "jaxcontact";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "jc/powerlaw";
  plugin.info = "jaxcontact power-law normal contact F = K d^a + C d^b sign(v)|v|^g";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_jc_powerlaw_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "jc/wall/powerlaw";
  plugin.info = "jaxcontact power-law normal contact with flat walls";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_jc_wall_powerlaw_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "jc/wall/region";
  plugin.info = "jaxcontact power-law normal contact, with friction, with the walls of a region";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_jc_wall_region_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "jc/history";
  plugin.info = "jaxcontact contact histories of pair style jc/powerlaw (internal)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_jc_history_creator;
  (*register_plugin)(&plugin, lmp);
}
