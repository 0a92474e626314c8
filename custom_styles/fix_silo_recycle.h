/* silo-lmp: fix silo/recycle -- continuous feed of a 2D silo
   (Hirshfeld, Radzyner & Rapaport, Phys. Rev. E 56, 4404 (1997), Sec. III C).
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.

   The fix detects base crossings every step, keeps the exit log and count,
   and computes where due grains go.  The relocation itself is performed
   between run chunks by the command `silo_recycle ID`
   (command_silo_recycle.cpp), which calls prepare_relocation(), moves the
   atoms with displace_atoms and calls finish_relocation().
   Syntax and rules: docs/recycler.md.                                      */

#ifndef SILO_FIX_SILO_RECYCLE_H
#define SILO_FIX_SILO_RECYCLE_H

#include "fix.h"

#include <cstdio>
#include <deque>
#include <map>
#include <random>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace LAMMPS_NS {

class FixSiloRecycle : public Fix {
 public:
  FixSiloRecycle(class LAMMPS *, int, char **);
  ~FixSiloRecycle() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_scalar() override;
  double compute_vector(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;

  // ---- interface for the silo_recycle command (call between runs) ----
  // Decide which grains are due and where they go; fill the per-atom
  // displacement array.  Returns the global number of atoms to displace.
  bigint prepare_relocation();
  // After displace_atoms: set velocities and spins, forget relocated grains.
  void finish_relocation();
  bool needs_relocation() const { return mode != MODE_PERIODIC; }
  const char *group_name() const;

 private:
  enum { MODE_RECYCLE, MODE_PERIODIC, MODE_SINGLE };
  enum { PLACE_LOWEST, PLACE_RANDOM };
  enum { EV_EXIT = 1, EV_REARM = 2 };

  int mode, place;
  int rigid;                   // 1: grains are rigid/small bodies (grain id = molecule id)
  std::string rigid_id;        // ID of the rigid/small fix
  std::string crl_id;          // ID of our internal compute rigid/local
  class Compute *crl;

  double base_y, x_lo, x_hi, diameter;
  double drop;                 // in grain diameters
  double strip_w;              // strip width (length)
  int nstrip;
  int vin_measured, vin_window;
  double vin_value;            // constant speed, or initial speed before any exit
  double gap, contact;         // length; contact 0 = r_i + r_j
  int orient_random;
  double jitter;
  int seed;
  double park_top, rearm, hold, freeze_y;
  std::string logname;
  int append;
  FILE *fp;

  // replicated on every rank: exited grains not yet recycled -> crossing step
  std::map<tagint, bigint> exited;
  std::deque<double> recent_vy;   // abs(vy) at the crossing of the last vin_window exits

  bigint nexit, nrecycled, nparked, ncalls;
  double last_vin, last_hmin, last_hmax;

  // per-atom displacement (dx, dy) read by displace_atoms via atom-style variables
  double **disp;

  // relocation prepared by prepare_relocation(): tag -> (vx, vy), and grain ids
  std::unordered_map<tagint, std::pair<double, double>> newvel;
  std::vector<tagint> moved_grains;
  int moved_to_park;

  std::mt19937_64 rng;    // used on rank 0 only
  double park_pitch;

  tagint grain_id(int i) const;
  void sync_events();
  int sync_every;
  int warned_bottom;    // rank 0: warned once that due grains reach the box bottom
  std::vector<double> buf;    // local records not yet merged: kind, gid, step, x, vx, vy
  std::unordered_set<tagint> buffered_exit, buffered_rearm;
  double inlet_speed() const;
  void check_post_force_order();
};

}    // namespace LAMMPS_NS

#endif
