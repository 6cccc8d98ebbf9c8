/* pair_style rolling/chrono: see pair_rolling_chrono.cpp. */

#ifndef GRANFLOW_PAIR_ROLLING_CHRONO_H
#define GRANFLOW_PAIR_ROLLING_CHRONO_H

#include "pair.h"

namespace LAMMPS_NS {

class PairRollingChrono : public Pair {
 public:
  PairRollingChrono(class LAMMPS *);
  ~PairRollingChrono() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;

 protected:
  enum { SPIN, RELATIVE };
  int kinematics = SPIN;
  double rmax = 0.0;
  double minvel = 1.0e-4;  // [m/s]
  int bodytype = 0;        // atoms of this type are shapes of one rigid body (0: none)
  double **mu_r = nullptr, **e_eff = nullptr, **beta = nullptr;
  void allocate();
};

}  // namespace LAMMPS_NS

#endif
