/* Registration of our fix styles in the stock (prebuilt) LIGGGHTS library.

   Upstream LIGGGHTS learns about a fix style at compile time: the build scans
   every header for a FixStyle(name,Class) block and generates style_fix.h,
   which Modify's constructor turns into entries of its private map
   Modify::fix_map (style name -> creator function; computes likewise in
   Modify::compute_map). Debian ships the library already built, so we add
   our entries to those maps at run time instead.

   The map is private and LIGGGHTS offers no public way to extend it. C++
   waives access checks for the template arguments of an explicit template
   instantiation ([temp.explicit]), so instantiating a template with
   &Modify::fix_map yields a member pointer to it, which a friend function
   hands out. This is the only place in the project that relies on the trick;
   an upstream source build does not need it (drop plugin/fix_*.{h,cpp} into
   src/ and rebuild).

   Restriction: the `clear` command recreates Modify with the stock map, so our
   styles are unknown after `clear`. */

#include "register_styles.h"

#include <map>
#include <string>

#include "compute.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"

#include "compute_energy_tangential.h"
#include "fix_damping_local.h"

namespace {

using LAMMPS_NS::Compute;
using LAMMPS_NS::Fix;
using LAMMPS_NS::LAMMPS;
using LAMMPS_NS::Modify;

// Same signature as Modify's private FixCreator typedef.
typedef Fix *(*FixCreator)(LAMMPS *, int, char **);
typedef std::map<std::string, FixCreator> *Modify::*FixMapMember;

struct FixMapTag {
  friend FixMapMember fix_map_member(FixMapTag);
};

template <FixMapMember M>
struct FixMapAccess {
  friend FixMapMember fix_map_member(FixMapTag) { return M; }
};

template struct FixMapAccess<&Modify::fix_map>;

// The same for the computes' map (Modify::ComputeCreator).
typedef Compute *(*ComputeCreator)(LAMMPS *, int, int, char **);
typedef std::map<std::string, ComputeCreator> *Modify::*ComputeMapMember;

struct ComputeMapTag {
  friend ComputeMapMember compute_map_member(ComputeMapTag);
};

template <ComputeMapMember M>
struct ComputeMapAccess {
  friend ComputeMapMember compute_map_member(ComputeMapTag) { return M; }
};

template struct ComputeMapAccess<&Modify::compute_map>;

template <class T>
Fix *create_fix(LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}

template <class T>
Compute *create_compute(LAMMPS *lmp, int iarg, int narg, char **arg)
{
  return new T(lmp, iarg, narg, arg);
}

}  // namespace

void rockshed::register_styles(LAMMPS *lmp)
{
  std::map<std::string, FixCreator> &fix_map = *(lmp->modify->*fix_map_member(FixMapTag()));
  fix_map["damping/local"] = &create_fix<LAMMPS_NS::FixDampingLocal>;
  std::map<std::string, ComputeCreator> &compute_map =
      *(lmp->modify->*compute_map_member(ComputeMapTag()));
  compute_map["energy/tangential"] = &create_compute<LAMMPS_NS::ComputeEnergyTangential>;
}
