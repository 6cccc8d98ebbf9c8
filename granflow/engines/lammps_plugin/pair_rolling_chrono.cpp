/* pair_style rolling/chrono: the rolling-friction torque of the drum reference's code, as a
   LAMMPS plugin, to be laid over pair granular (which then has no rolling model):

     pair_style hybrid/overlay granular rolling/chrono KINEMATICS RMAX [MINVEL] [body TYPE]
     pair_coeff * * granular ...
     pair_coeff * * rolling/chrono MU_R E NU E_REST

   The torque on each grain of a contact is mu_r F_n (s_i x u), as in Chrono's multicore SMC
   solver modified by the reference's first author (cecilysunday/chrono,
   src/chrono_multicore/solver/ChIterativeSolverMulticoreSMC.cpp at 2f03ee3), with
     s_i   the contact point from the grain's centre ((R_i - delta/2) along the normal),
     F_n   the Hertz normal force with its damping, F_n = kn delta - gn v_n
           (kn = 4/3 E* sqrt(R* delta), gn = -2 sqrt(5/6) beta sqrt(2 E* sqrt(R* delta) m*),
           beta = ln e / sqrt(ln^2 e + pi^2)), as that solver computes it,
     u     the direction of the rolling velocity, by KINEMATICS:
           spin      v_rot = w_j x s_j - w_i x s_i (the reference: the spins' contact-point
                     velocity), zero torque below MINVEL [m/s] (default 1e-4);
           relative  v_rot = -R_i (w_i - w_j) x n (LIGGGHTS' CDT and LAMMPS' SDS take the
                     relative rotation), with the same force and threshold,
   body TYPE (spin kinematics): atoms of TYPE are the sphere shapes of one rigid body whose
           centre of mass is at rest, as Chrono builds a drum's lining ring (one body of many
           spheres turning about the drum's axis; cecilysunday/chrono-isae, sims/rundrum.cpp).
           Chrono's s_j then runs from that centre, and w_j x s_j is the body's velocity at
           the contact point: v_j + w_j x s_j for the shape's own centre x_j and arm s_j. A
           grain moving with the body thus sees the body's speed as rolling velocity,
   so that the two differ in the kinematics alone. Not reproduced: the reference switches
   rolling friction off during a contact's first collision time (that needs the contact's
   age). RMAX [m] is the largest grain radius (the neighbour cutoff is 2 RMAX). No energy or
   virial is tallied: the torque does no work on positions. Units SI. */

#include "pair_rolling_chrono.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

PairRollingChrono::PairRollingChrono(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 0;
  restartinfo = 0;
  one_coeff = 0;
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;
}

PairRollingChrono::~PairRollingChrono()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(mu_r);
    memory->destroy(e_eff);
    memory->destroy(beta);
  }
}

void PairRollingChrono::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(mu_r, n, n, "pair:mu_r");
  memory->create(e_eff, n, n, "pair:e_eff");
  memory->create(beta, n, n, "pair:beta");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
}

void PairRollingChrono::settings(int narg, char **arg)
{
  if (narg < 2 || narg > 5)
    error->all(FLERR, "Illegal pair_style rolling/chrono command: expected KINEMATICS RMAX [MINVEL] [body TYPE]");
  if (strcmp(arg[0], "spin") == 0) kinematics = SPIN;
  else if (strcmp(arg[0], "relative") == 0) kinematics = RELATIVE;
  else error->all(FLERR, "pair_style rolling/chrono: kinematics must be spin or relative, not {}", arg[0]);
  rmax = utils::numeric(FLERR, arg[1], false, lmp);
  if (rmax <= 0.0) error->all(FLERR, "pair_style rolling/chrono: RMAX must be positive");
  bodytype = 0;
  for (int k = 2; k < narg; k++) {
    if (strcmp(arg[k], "body") == 0) {
      if (k + 1 >= narg) error->all(FLERR, "pair_style rolling/chrono: body needs an atom type");
      bodytype = utils::inumeric(FLERR, arg[++k], false, lmp);
      if (bodytype < 1) error->all(FLERR, "pair_style rolling/chrono: body type must be >= 1");
    } else if (k == 2) {
      minvel = utils::numeric(FLERR, arg[k], false, lmp);
    } else {
      error->all(FLERR, "pair_style rolling/chrono: unknown argument {}", arg[k]);
    }
  }
  if (bodytype > 0 && kinematics != SPIN)
    error->all(FLERR, "pair_style rolling/chrono: body applies to the spin kinematics only");
}

void PairRollingChrono::coeff(int narg, char **arg)
{
  if (narg != 6) error->all(FLERR, "pair_coeff rolling/chrono: expected I J MU_R E NU E_REST");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double mu = utils::numeric(FLERR, arg[2], false, lmp);
  const double young = utils::numeric(FLERR, arg[3], false, lmp);
  const double nu = utils::numeric(FLERR, arg[4], false, lmp);
  const double rest = utils::numeric(FLERR, arg[5], false, lmp);
  if (mu < 0.0 || young <= 0.0 || nu <= -1.0 || nu >= 0.5 || rest <= 0.0 || rest > 1.0)
    error->all(FLERR, "pair_coeff rolling/chrono: need MU_R >= 0, E > 0, -1 < NU < 0.5, 0 < E_REST <= 1");
  const double loge = std::log(rest < 1.0 ? rest : 1.0 - 1e-15);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      mu_r[i][j] = mu;
      e_eff[i][j] = young / (2.0 * (1.0 - nu * nu));  // 1/E* = 2 (1 - nu^2) / E for like grains
      beta[i][j] = loge / std::sqrt(loge * loge + M_PI * M_PI);
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

void PairRollingChrono::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair_style rolling/chrono requires atom_style sphere");
  if (!comm->ghost_velocity) error->all(FLERR, "pair_style rolling/chrono requires ghost velocities: comm_modify vel yes");
  neighbor->add_request(this, NeighConst::REQ_SIZE);
}

double PairRollingChrono::init_one(int i, int j)
{
  if (setflag[i][j] == 0) error->all(FLERR, "pair_coeff rolling/chrono: not all pair coefficients are set");
  mu_r[j][i] = mu_r[i][j];
  e_eff[j][i] = e_eff[i][j];
  beta[j][i] = beta[i][j];
  return 2.0 * rmax;
}

void PairRollingChrono::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  double **x = atom->x, **v = atom->v, **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[j][0] - x[i][0], dy = x[j][1] - x[i][1], dz = x[j][2] - x[i][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum || rsq == 0.0) continue;
      const int ti = type[i], tj = type[j];
      if (mu_r[ti][tj] <= 0.0) continue;
      const double r = std::sqrt(rsq);
      const double n[3] = {dx / r, dy / r, dz / r};  // from i to j
      const double delta = radsum - r;
      const double vn = (v[j][0] - v[i][0]) * n[0] + (v[j][1] - v[i][1]) * n[1] + (v[j][2] - v[i][2]) * n[2];
      const double reff = radius[i] * radius[j] / radsum;
      const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      const double sn = 2.0 * e_eff[ti][tj] * std::sqrt(reff * delta);
      const double fn = (2.0 / 3.0) * sn * delta + 2.0 * std::sqrt(5.0 / 6.0) * beta[ti][tj] * std::sqrt(sn * meff) * vn;
      const double si = radius[i] - 0.5 * delta, sj = radius[j] - 0.5 * delta;  // lever arms
      double vr[3];
      if (kinematics == SPIN) {  // w_j x (-sj n) - w_i x (si n) = -(si w_i + sj w_j) x n
        const double w[3] = {si * omega[i][0] + sj * omega[j][0], si * omega[i][1] + sj * omega[j][1],
                             si * omega[i][2] + sj * omega[j][2]};
        vr[0] = -(w[1] * n[2] - w[2] * n[1]);
        vr[1] = -(w[2] * n[0] - w[0] * n[2]);
        vr[2] = -(w[0] * n[1] - w[1] * n[0]);
        if (bodytype > 0) {  // a body's shape: its velocity at the contact, from the body's centre
          const double sj_body = (tj == bodytype) ? 1.0 : 0.0, si_body = (ti == bodytype) ? 1.0 : 0.0;
          for (int k = 0; k < 3; k++) vr[k] += sj_body * v[j][k] - si_body * v[i][k];
        }
      } else {  // -R_i (w_i - w_j) x n
        const double w[3] = {si * (omega[i][0] - omega[j][0]), si * (omega[i][1] - omega[j][1]),
                             si * (omega[i][2] - omega[j][2])};
        vr[0] = -(w[1] * n[2] - w[2] * n[1]);
        vr[1] = -(w[2] * n[0] - w[0] * n[2]);
        vr[2] = -(w[0] * n[1] - w[1] * n[0]);
      }
      const double vmag = std::sqrt(vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2]);
      if (vmag <= minvel) continue;
      const double u[3] = {vr[0] / vmag, vr[1] / vmag, vr[2] / vmag};
      const double nxu[3] = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
      // torque on i: mu_r F_n (s_i x u) with s_i = si n; on j: -mu_r F_n (s_j x u) with s_j = -sj n
      // (spin kinematics); relative kinematics: the same torque, opposite on j, each on its own arm
      const double ci = mu_r[ti][tj] * fn * si;
      const double cj = (kinematics == SPIN ? 1.0 : -1.0) * mu_r[ti][tj] * fn * sj;
      torque[i][0] += ci * nxu[0];
      torque[i][1] += ci * nxu[1];
      torque[i][2] += ci * nxu[2];
      if (newton_pair || j < nlocal) {
        torque[j][0] += cj * nxu[0];
        torque[j][1] += cj * nxu[1];
        torque[j][2] += cj * nxu[2];
      }
    }
  }
}
