/* silo-lmp: the recycler's random stream, the same numbers on every platform.
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.

   The LAMMPS wheel ships no random_park.h / random_mars.h, and the C++ standard
   distributions (std::uniform_real_distribution) are implementation-defined, so
   exit logs would differ between standard libraries.  This is SplitMix64
   (G. L. Steele, D. Lea and C. H. Flood, "Fast splittable pseudorandom number
   generators", OOPSLA 2014) with D. Stafford's "Mix13" output function: the
   state is a 64-bit Weyl sequence, state += 0x9e3779b97f4a7c15, and each output
   is the new state scrambled by z = (z ^ z>>30) * 0xbf58476d1ce4e5b9,
   z = (z ^ z>>27) * 0x94d049bb133111eb, z ^ z>>31.  The same stream as Java's
   java.util.SplittableRandom(seed): next() = nextLong(), uniform() = nextDouble()
   (the top 53 bits times 2^-53, in [0, 1)).  Period 2^64.  Only unsigned 64-bit
   integer arithmetic and one exact conversion to double: reproducible everywhere.
   Check value (the published SplitMix64 test vector): seed 1234567 gives
   6457827717110365317, 3203168211198807973, 9817491932198370423 (tested in
   tests/test_recycle_random.py).
*/

#ifndef SILO_RECYCLE_RANDOM_H
#define SILO_RECYCLE_RANDOM_H

#include <cstdint>

namespace LAMMPS_NS {

class RecycleRandom {
 public:
  explicit RecycleRandom(std::uint64_t seed = 0) : state(seed) {}
  void seed(std::uint64_t s) { state = s; }
  // the whole state (restart files: the stream continues exactly where it was)
  std::uint64_t get_state() const { return state; }
  void set_state(std::uint64_t s) { state = s; }

  // next 64 random bits
  std::uint64_t next()
  {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  // uniform in [0, 1): the top 53 bits times 2^-53
  double uniform() { return (double) (next() >> 11) * (1.0 / 9007199254740992.0); }

 private:
  std::uint64_t state;
};

}    // namespace LAMMPS_NS

#endif
