/* -*- c++ -*- ----------------------------------------------------------
   DEMFEM package for LAMMPS: pair style demfem/granular.
   Frictional contact between spheres with rolling/twisting resistance,
   bonded ("glued") contacts, elastic energy and dissipated work.
   The contact laws themselves live in core/demfem_contact.h (C11).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(demfem/granular,PairDEMFEMGranular);
// clang-format on
#else

#ifndef LMP_PAIR_DEMFEM_GRANULAR_H
#define LMP_PAIR_DEMFEM_GRANULAR_H

#include "pair.h"

#include "demfem_contact.h"

#include <functional>
#include <string>

namespace LAMMPS_NS {

class PairDEMFEMGranular : public Pair {
  friend class FixDEMFEMGranularState;

 public:
  PairDEMFEMGranular(class LAMMPS *);
  ~PairDEMFEMGranular() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  void setup() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void reset_dt() override;
  double single(int, int, int, int, double, double, double, double &) override;
  double memory_usage() override;
#ifdef DEMFEM_HAVE_PAIR_ATOM2CUT
  double atom2cut(int) override;    // contact cutoffs for neighbor multi, as pair granular's
  double radii2cut(double, double) override;
#endif
  void *extract(const char *, int &) override;
  // name of the per-atom weight vector (without "d_"), empty without the weight keyword
  const std::string &weight_vector_name() const { return weight_name; }
  // contact weights from fix demfem (contact_weight segment) instead of the mean of the two
  // atoms' weights: set by the fix at its init (nullptr: the mean), cleared at init_style
  void use_segment_weights(class FixDEMFEM *f) { segment_fix = f; }
  void forget_segment_weights(const class FixDEMFEM *f)
  {
    if (segment_fix == f) segment_fix = nullptr;
  }
  // every contact once, unweighted, history not advanced: fn(i, j, force on i from j)
  void for_each_contact(const std::function<void(int, int, const double *)> &fn);
  // the weighted elastic forces and torques of every contact at the current positions, added
  // to f and t [nall][3] as compute() adds them, with the history springs advanced by v dt on
  // copies (the history is left unchanged) and the dashpots off: differenced by fix demfem for
  // the contact stiffness of its critical time step
  void elastic_step_forces(double **f, double **t);
  // the signature of Pair::transfer_history changed in 2023 (a feature test on pair.h,
  // cmake/LAMMPSFeatures.cmake, says which one this LAMMPS has)
#ifdef DEMFEM_HAVE_TRANSFER_HISTORY_IJ
  void transfer_history(double *, double *, int, int) override;
#else
  void transfer_history(double *, double *) override;
#endif

 protected:
  double dt;
  int freeze_group_bit;
  int use_history, size_history;
  demfem_contact_layout layout;                  // history offsets and size (core)
  double hsign[DEMFEM_CONTACT_HIST_MAX];         // sign of each history entry under i<->j
  int legacy_history;                     // 1: negate rolling/twisting history on swap
  int gran_legacy;                        // 1: gran/hooke|hertz/history arithmetic
  int dissipation_flag;                   // 1: accumulate the dissipated work
  int neighprev;

  double *onerad_dynamic, *onerad_frozen;
  double *maxrad_dynamic, *maxrad_frozen;

  class FixDummy *fix_dummy;
  class FixNeighHistory *fix_history;
  class FixDEMFEMGranularState *fix_state;    // carries dissipated/nbroken through restarts

  // per-type-pair parameters, (ntypes+1)^2 flat array
  demfem_contact_params *params;
  double **cutoff_type;
  double cutoff_global;
  // per-type "material" values for mixing hertz/material and mindlin NULL
  double **Emod, **poiss;
  int **ktnull;    // 1 if kt was given as NULL (derived from E, nu)
  int uniform;     // 1 if all type pairs use the same model identifiers

  // weight
  std::string weight_name;
  int weight_index;
  class FixDEMFEM *segment_fix;
  double contact_weight(const double *, int, int) const;

  // bonding
  int bond_enabled;        // any pair_coeff with "bond"
  double bond_tol;         // gap tolerance for bonding
  bigint bond_step;        // timestep at which to bond; -1: first force evaluation
  int bond_pending;        // bonding still to be done
  double bond_maxgap;      // bonds break when the gap exceeds this (set from the skin)

  // accumulated quantities
  double dissipated;       // work dissipated on this rank
  double nbonds_local;     // intact bonds on this rank (last compute)
  double nbroken_local;    // bonds broken on this rank (cumulative)

  void allocate();
  // elastic: the history springs advanced by v dt (on the caller's copy h), the dashpots off
  bool evaluate_contact(int, int, int, int, double, double *, demfem_contact &, bool elastic = false);
  void visit_contacts(bool elastic, const std::function<void(int, int, const demfem_contact &)> &fn);
  template <int NORMAL, int TANG, int ROLL, int TWIST, int DISS> void eval(int eflag);
  template <int D, int NORMAL, int TANG, int ROLL> void dispatch_twist(int eflag);
  template <int D, int NORMAL, int TANG> void dispatch_roll(int eflag);
  template <int D, int NORMAL> void dispatch_tang(int eflag);
  template <int D> void dispatch_normal(int eflag);
  void do_bonding();
  void check_uniform();
  demfem_contact_params &P(int i, int j) { return params[i * np1 + j]; }
  int np1;    // ntypes + 1 at allocation
};

}    // namespace LAMMPS_NS

#endif
#endif
