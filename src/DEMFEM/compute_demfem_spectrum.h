/* -*- c++ -*- ----------------------------------------------------------
   DEMFEM package for LAMMPS: compute demfem/spectrum.
   The spectral energy of per-atom fields (or fix demfem's nodal field)
   binned along a line: a thin adapter over core/demfem_spectrum.h (FFTW).
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(demfem/spectrum,ComputeDEMFEMSpectrum);
// clang-format on
#else

#ifndef LMP_COMPUTE_DEMFEM_SPECTRUM_H
#define LMP_COMPUTE_DEMFEM_SPECTRUM_H

#include "compute.h"

#include <string>
#include <vector>

struct demfem_spectrum;

namespace LAMMPS_NS {

class ComputeDEMFEMSpectrum : public Compute {
 public:
  ComputeDEMFEMSpectrum(class LAMMPS *, int, char **);
  ~ComputeDEMFEMSpectrum() override;
  void init() override;
  void compute_array() override;
  double memory_usage() override;

 private:
  // a per-atom quantity (coordinate or value), or a nodal one with *nodes*
  enum Kind { POSITION, VELOCITY, DISPLACEMENT, COMPUTE, FIX, VARIABLE };
  struct Source {
    std::string arg;    // as given, for messages
    Kind kind;
    int index;          // component 0..2 (POSITION, VELOCITY, DISPLACEMENT); column 1.. or 0 (COMPUTE, FIX)
    std::string id;     // compute/fix ID or variable name
    int where;          // compute/fix/variable index, found by resolve()
  };
  Source coord;
  std::vector<Source> values;
  std::string nodes_id;    // fix demfem ID with *nodes*, else empty
  int nbins;
  double lo, hi;
  demfem_spectrum *sp;
  std::vector<double> energy, point, buffer;

  Source parse(const std::string &arg, bool is_coord);
  void resolve(Source &);
  void bin_atoms();
  void bin_nodes();
  // the source's per-atom values of the nlocal owned atoms, into buffer[k * nlocal + i]
  void fill(const Source &, int k, int nlocal);
};

}    // namespace LAMMPS_NS

#endif
#endif
