/* libdemfem (internal): interpolation rows (N_fit, N_ghost) checked and split by the role of
 * their columns, for demfem_coupling.c and demfem_coupling_part.c. */
#ifndef DEMFEM_ROWS_H
#define DEMFEM_ROWS_H

#include <stdint.h>

#include "demfem_coupling.h"
#include "demfem_error.h"

/* Owned CSR rows over a sub-space of the nodes: ptr[n_rows + 1], col, val. */
typedef struct demfem_rows {
  int32_t *ptr, *col;
  double *val;
} demfem_rows;

void demfem_rows_free(demfem_rows *m);

/* who: the message's prefix ("coupling").  m may be NULL or have 0 rows.  DEMFEM_ERR_ARG for
 * a bad row_ptr, a column outside [0, n_nodes) or a value that is not finite. */
demfem_code demfem_rows_check(const char *who, const char *name, const demfem_csr_view *m, int32_t n_nodes,
                              demfem_error *err);

/* Split m's nonzero entries: a column a with ppos[a] >= 0 goes to P as ppos[a], the others to
 * F as fpos[a] (fpos NULL: a itself).  0 if out of memory. */
int demfem_rows_split(const demfem_csr_view *m, const int32_t *ppos, const int32_t *fpos, demfem_rows *P,
                      demfem_rows *F);

#endif
