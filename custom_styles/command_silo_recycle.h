/* silo-lmp: command silo_recycle -- performs the relocation prepared by
   fix silo/recycle, between run chunks:
       run N pre yes every M "silo_recycle FIXID"
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.        */

#ifndef SILO_COMMAND_SILO_RECYCLE_H
#define SILO_COMMAND_SILO_RECYCLE_H

#include "command.h"

namespace LAMMPS_NS {

class CommandSiloRecycle : public Command {
 public:
  CommandSiloRecycle(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
