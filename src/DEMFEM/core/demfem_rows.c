/* libdemfem (internal): interpolation rows checked and split (see demfem_rows.h). */
#include "demfem_rows.h"

#include <math.h>
#include <stdlib.h>

static void *xcalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

void demfem_rows_free(demfem_rows *m)
{
  free(m->ptr);
  free(m->col);
  free(m->val);
  m->ptr = m->col = NULL;
  m->val = NULL;
}

demfem_code demfem_rows_check(const char *who, const char *name, const demfem_csr_view *m, int32_t n_nodes,
                              demfem_error *err)
{
  if (!m || m->n_rows == 0) return DEMFEM_OK;
  if (m->n_rows < 0) return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s has %d rows", who, name, m->n_rows);
  if (!m->row_ptr) return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s row_ptr is NULL", who, name);
  if (m->row_ptr[0] != 0)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s row_ptr[0] = %d, expected 0", who, name, m->row_ptr[0]);
  for (int32_t i = 0; i < m->n_rows; ++i)
    if (m->row_ptr[i + 1] < m->row_ptr[i])
      return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s row_ptr decreases at row %d", who, name, i);
  if (m->row_ptr[m->n_rows] > 0 && (!m->cols || !m->vals))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s cols or vals is NULL", who, name);
  for (int32_t e = 0; e < m->row_ptr[m->n_rows]; ++e) {
    if (m->cols[e] < 0 || m->cols[e] >= n_nodes)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s entry %d has node %d outside [0, %d)", who, name, e,
                              m->cols[e], n_nodes);
    if (!isfinite(m->vals[e]))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "%s: %s entry %d (row with node %d) is not finite", who, name, e,
                              m->cols[e]);
  }
  return DEMFEM_OK;
}

int demfem_rows_split(const demfem_csr_view *m, const int32_t *ppos, const int32_t *fpos, demfem_rows *P,
                      demfem_rows *F)
{
  const int32_t n = m ? m->n_rows : 0, nnz = n ? m->row_ptr[n] : 0;
  int32_t np = 0, nf = 0;
  P->ptr = xcalloc((size_t)n + 1, sizeof(int32_t));
  F->ptr = xcalloc((size_t)n + 1, sizeof(int32_t));
  P->col = xcalloc((size_t)nnz, sizeof(int32_t));
  F->col = xcalloc((size_t)nnz, sizeof(int32_t));
  P->val = xcalloc((size_t)nnz, sizeof(double));
  F->val = xcalloc((size_t)nnz, sizeof(double));
  if (!P->ptr || !F->ptr || !P->col || !F->col || !P->val || !F->val) return 0;
  for (int32_t i = 0; i < n; ++i) {
    for (int32_t e = m->row_ptr[i]; e < m->row_ptr[i + 1]; ++e) {
      const int32_t a = m->cols[e];
      if (m->vals[e] == 0.0) continue;
      if (ppos[a] >= 0)
        P->col[np] = ppos[a], P->val[np++] = m->vals[e];
      else
        F->col[nf] = fpos ? fpos[a] : a, F->val[nf++] = m->vals[e];
    }
    P->ptr[i + 1] = np;
    F->ptr[i + 1] = nf;
  }
  return 1;
}
