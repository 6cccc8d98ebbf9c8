/* fix rolling/chrono/plates: see fix_rolling_chrono_plates.cpp. */

#ifndef GRANFLOW_FIX_ROLLING_CHRONO_PLATES_H
#define GRANFLOW_FIX_ROLLING_CHRONO_PLATES_H

#include "fix.h"

namespace LAMMPS_NS {

class FixRollingChronoPlates : public Fix {
 public:
  FixRollingChronoPlates(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;

 protected:
  double mu_r, e_eff, beta, ylo, yhi, omega, minvel = 1.0e-4;
};

}  // namespace LAMMPS_NS

#endif
