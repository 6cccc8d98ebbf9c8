/* Registers pair_style rolling/chrono and fix rolling/chrono/plates with a LAMMPS built with
   the PLUGIN package:
     plugin load rollingchrono.so */

#include "lammps.h"
#include "fix_rolling_chrono_plates.h"
#include "pair_rolling_chrono.h"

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

using namespace LAMMPS_NS;

static Pair *rolling_chrono_creator(LAMMPS *lmp)
{
  return new PairRollingChrono(lmp);
}

static Fix *rolling_chrono_plates_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixRollingChronoPlates(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  plugin.version = static_cast<LAMMPS *>(lmp)->version;  // the loader compares it with itself
  plugin.style = "pair";
  plugin.name = "rolling/chrono";
  plugin.info = "rolling friction of Chrono's multicore SMC solver (granflow)";
  plugin.author = "granflow";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &rolling_chrono_creator;
  plugin.handle = handle;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "rolling/chrono/plates";
  plugin.info = "rolling friction of Chrono's multicore SMC solver against a drum's turning end plates (granflow)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &rolling_chrono_plates_creator;
  (*register_plugin)(&plugin, lmp);
}
