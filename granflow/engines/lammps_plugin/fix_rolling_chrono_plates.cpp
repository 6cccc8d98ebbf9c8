/* fix rolling/chrono/plates: the rolling torque of the drum reference's code (Chrono's
   multicore SMC solver, as pair_style rolling/chrono) on grains touching a drum's two flat end
   plates, where Chrono builds the plates as one rigid body turning about the drum's axis:

     fix ID GROUP rolling/chrono/plates MU_R E NU E_REST YLO YHI PERIOD [MINVEL]

   The plates are the planes y = YLO and y = YHI; the body turns about the y axis through the
   origin with period PERIOD [s] (right-handed about +y, as fix move rotate; 0: at rest). For a
   grain of radius R overlapping a plate by delta, along n (from the grain towards the plate):
     s_i   = (R - delta/2) n, the contact point from the grain's centre,
     F_n   = the Hertz force with its damping against a plate of the same material (R* = R,
             m* = m), as pair_style rolling/chrono computes it, with restitution E_REST,
     v_rot = w_p x s_p - w_i x s_i, where w_p x s_p = omega y x (x_i + s_i) is the plate body's
             velocity at the contact point (Chrono's s_p runs from the body's centre, on the axis),
     torque on the grain mu_r F_n (s_i x u), u = v_rot / |v_rot|, none below MINVEL [m/s]
   (default 1e-4). A grain carried along by a plate thus sees the plate's speed as rolling
   velocity. The normal and tangential forces stay with the plates' wall fix, which should have
   no rolling model of its own. Units SI. */

#include "fix_rolling_chrono_plates.h"

#include "atom.h"
#include "error.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

FixRollingChronoPlates::FixRollingChronoPlates(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (narg < 10 || narg > 11)
    error->all(FLERR, "Illegal fix rolling/chrono/plates command: expected MU_R E NU E_REST YLO YHI PERIOD [MINVEL]");
  mu_r = utils::numeric(FLERR, arg[3], false, lmp);
  const double young = utils::numeric(FLERR, arg[4], false, lmp);
  const double nu = utils::numeric(FLERR, arg[5], false, lmp);
  const double rest = utils::numeric(FLERR, arg[6], false, lmp);
  ylo = utils::numeric(FLERR, arg[7], false, lmp);
  yhi = utils::numeric(FLERR, arg[8], false, lmp);
  const double period = utils::numeric(FLERR, arg[9], false, lmp);
  if (narg == 11) minvel = utils::numeric(FLERR, arg[10], false, lmp);
  if (mu_r < 0.0 || young <= 0.0 || nu <= -1.0 || nu >= 0.5 || rest <= 0.0 || rest > 1.0 || yhi <= ylo)
    error->all(FLERR, "fix rolling/chrono/plates: need MU_R >= 0, E > 0, -1 < NU < 0.5, 0 < E_REST <= 1, YLO < YHI");
  e_eff = young / (2.0 * (1.0 - nu * nu));
  const double loge = std::log(rest < 1.0 ? rest : 1.0 - 1e-15);
  beta = loge / std::sqrt(loge * loge + M_PI * M_PI);
  omega = period == 0.0 ? 0.0 : 2.0 * M_PI / period;
}

int FixRollingChronoPlates::setmask()
{
  return POST_FORCE;
}

void FixRollingChronoPlates::init()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "fix rolling/chrono/plates requires atom_style sphere");
}

void FixRollingChronoPlates::setup(int vflag)
{
  post_force(vflag);
}

void FixRollingChronoPlates::post_force(int)
{
  double **x = atom->x, **v = atom->v, **w = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double plate_y[2] = {yhi, ylo}, plate_n[2] = {1.0, -1.0};  // n from the grain to the plate

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    for (int p = 0; p < 2; p++) {
      const double sgn = plate_n[p];
      const double delta = radius[i] - sgn * (plate_y[p] - x[i][1]);
      if (delta <= 0.0) continue;
      const double vn = -sgn * v[i][1];  // the plate's normal speed less the grain's, along n
      const double sn = 2.0 * e_eff * std::sqrt(radius[i] * delta);
      const double fn = (2.0 / 3.0) * sn * delta + 2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(sn * rmass[i]) * vn;
      const double si = radius[i] - 0.5 * delta;
      const double s[3] = {0.0, sgn * si, 0.0};
      const double c[3] = {x[i][0], x[i][1] + s[1], x[i][2]};
      // omega y x c - w_i x s
      const double vr[3] = {omega * c[2] - (w[i][1] * s[2] - w[i][2] * s[1]),
                            -(w[i][2] * s[0] - w[i][0] * s[2]),
                            -omega * c[0] - (w[i][0] * s[1] - w[i][1] * s[0])};
      const double vmag = std::sqrt(vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2]);
      if (vmag <= minvel) continue;
      const double k = mu_r * fn / vmag;
      torque[i][0] += k * (s[1] * vr[2] - s[2] * vr[1]);
      torque[i][1] += k * (s[2] * vr[0] - s[0] * vr[2]);
      torque[i][2] += k * (s[0] * vr[1] - s[1] * vr[0]);
    }
  }
}
