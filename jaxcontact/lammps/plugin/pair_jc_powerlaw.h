/* jaxcontact LAMMPS plugin: pair style jc/powerlaw, the normal force
   F = K delta^alpha + C delta^beta sign(v) |v|^gamma between finite-size spheres.

   Copyright (C) 2025 the jaxcontact authors.

   This program is free software; you can redistribute it and/or modify it under the terms of the
   GNU General Public License version 2 as published by the Free Software Foundation.

   This program is distributed in the hope that it will be useful, but WITHOUT ANY WARRANTY;
   without even the implied warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See
   the GNU General Public License for more details: the file COPYING in this folder.

   SPDX-License-Identifier: GPL-2.0-only
*/

#ifndef JC_PAIR_JC_POWERLAW_H
#define JC_PAIR_JC_POWERLAW_H

#include "pair.h"

#include "jc_friction.h"

#include <string>

namespace LAMMPS_NS {

class PairJCPowerLaw : public Pair {
 public:
  PairJCPowerLaw(class LAMMPS *);
  ~PairJCPowerLaw() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;

 protected:
  JaxContact::ContactLaw **coeffs;    // per type pair
  int nslots;                         // contacts an atom may have at once (with friction)
  class FixJCHistory *history;        // the contact histories, where some type pair has friction
  std::string history_id;             // its fix ID (the fix may be deleted before the pair)
  double **cut;                     // per type pair cutoff given with the cutoff keyword, or -1
  double *onerad, *maxrad;          // per type largest radius (this rank, all ranks)
  void allocate();
  [[noreturn]] void too_many_contacts(tagint);
};

}    // namespace LAMMPS_NS

#endif
