#ifndef ROCKSHED_REGISTER_STYLES_H
#define ROCKSHED_REGISTER_STYLES_H

namespace LAMMPS_NS { class LAMMPS; }

namespace rockshed {

// Adds this project's styles (fix damping/local, compute energy/budget, fix progress)
// to the style tables of a LAMMPS instance
// created from the stock LIGGGHTS library. Call it after `new LAMMPS(...)`
// and before any input is read.
void register_styles(LAMMPS_NS::LAMMPS *lmp);

}

#endif
