/* mpicount: an MPI profiling-interface (PMPI) shim that counts, per rank, the calls and the
 * bytes each MPI communication function sends, and the rank's peak resident memory.
 *
 * Build:  mpicc -O2 -shared -fPIC -o libmpicount.so mpicount.c
 * Use:    LD_PRELOAD=./libmpicount.so MPICOUNT_OUT=prefix mpirun -np 2 lmp -in ...
 * At MPI_Finalize every rank writes prefix.<rank> with one line per function used,
 *   <function> <calls> <bytes>
 * then "VmHWM <kB>" (the peak resident set size, /proc/self/status) and "CPU <seconds>" (the
 * rank's user + system CPU time, getrusage: on a machine shared with other jobs it measures
 * the rank's own work where wall time measures the load; a rank waiting in MPI may spin, and
 * that counts).
 *
 * Bytes are what the calling rank hands to MPI: count x type size for point-to-point sends
 * and for the send side of collectives (for MPI_Allreduce, MPI_Reduce, MPI_Bcast and
 * MPI_Scan that is the buffer each rank contributes; how the library moves it is not
 * counted).  Receives are not counted: every byte received was counted once by its sender.
 * bench/parallel/bench.py takes differences of two run lengths, so that the setup cancels. */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

enum { C_SEND, C_ISEND, C_SENDRECV, C_ALLREDUCE, C_REDUCE, C_BCAST, C_ALLGATHER, C_ALLGATHERV,
       C_GATHER, C_GATHERV, C_SCATTER, C_SCATTERV, C_ALLTOALL, C_ALLTOALLV, C_SCAN, C_N };
static const char *names[C_N] = {"MPI_Send",      "MPI_Isend",      "MPI_Sendrecv", "MPI_Allreduce",
                                 "MPI_Reduce",    "MPI_Bcast",      "MPI_Allgather", "MPI_Allgatherv",
                                 "MPI_Gather",    "MPI_Gatherv",    "MPI_Scatter",  "MPI_Scatterv",
                                 "MPI_Alltoall",  "MPI_Alltoallv",  "MPI_Scan"};
static long long ncalls[C_N], nbytes[C_N];

static long long bytes_of(int count, MPI_Datatype type)
{
  int size = 0;
  if (type != MPI_DATATYPE_NULL) PMPI_Type_size(type, &size);
  return (long long) count * size;
}

static void tally(int which, long long bytes)
{
  ncalls[which]++;
  nbytes[which] += bytes;
}

int MPI_Send(const void *buf, int count, MPI_Datatype type, int dest, int tag, MPI_Comm comm)
{
  tally(C_SEND, bytes_of(count, type));
  return PMPI_Send(buf, count, type, dest, tag, comm);
}

int MPI_Isend(const void *buf, int count, MPI_Datatype type, int dest, int tag, MPI_Comm comm,
              MPI_Request *req)
{
  tally(C_ISEND, bytes_of(count, type));
  return PMPI_Isend(buf, count, type, dest, tag, comm, req);
}

int MPI_Sendrecv(const void *sbuf, int scount, MPI_Datatype stype, int dest, int stag, void *rbuf,
                 int rcount, MPI_Datatype rtype, int src, int rtag, MPI_Comm comm, MPI_Status *st)
{
  tally(C_SENDRECV, bytes_of(scount, stype));
  return PMPI_Sendrecv(sbuf, scount, stype, dest, stag, rbuf, rcount, rtype, src, rtag, comm, st);
}

int MPI_Allreduce(const void *sbuf, void *rbuf, int count, MPI_Datatype type, MPI_Op op,
                  MPI_Comm comm)
{
  tally(C_ALLREDUCE, bytes_of(count, type));
  return PMPI_Allreduce(sbuf, rbuf, count, type, op, comm);
}

int MPI_Reduce(const void *sbuf, void *rbuf, int count, MPI_Datatype type, MPI_Op op, int root,
               MPI_Comm comm)
{
  tally(C_REDUCE, bytes_of(count, type));
  return PMPI_Reduce(sbuf, rbuf, count, type, op, root, comm);
}

int MPI_Bcast(void *buf, int count, MPI_Datatype type, int root, MPI_Comm comm)
{
  int me;
  PMPI_Comm_rank(comm, &me);
  tally(C_BCAST, me == root ? bytes_of(count, type) : 0);
  return PMPI_Bcast(buf, count, type, root, comm);
}

int MPI_Allgather(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf, int rcount,
                  MPI_Datatype rtype, MPI_Comm comm)
{
  tally(C_ALLGATHER, bytes_of(scount, stype));
  return PMPI_Allgather(sbuf, scount, stype, rbuf, rcount, rtype, comm);
}

int MPI_Allgatherv(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf,
                   const int *rcounts, const int *displs, MPI_Datatype rtype, MPI_Comm comm)
{
  tally(C_ALLGATHERV, bytes_of(scount, stype));
  return PMPI_Allgatherv(sbuf, scount, stype, rbuf, rcounts, displs, rtype, comm);
}

int MPI_Gather(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf, int rcount,
               MPI_Datatype rtype, int root, MPI_Comm comm)
{
  tally(C_GATHER, bytes_of(scount, stype));
  return PMPI_Gather(sbuf, scount, stype, rbuf, rcount, rtype, root, comm);
}

int MPI_Gatherv(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf, const int *rcounts,
                const int *displs, MPI_Datatype rtype, int root, MPI_Comm comm)
{
  tally(C_GATHERV, bytes_of(scount, stype));
  return PMPI_Gatherv(sbuf, scount, stype, rbuf, rcounts, displs, rtype, root, comm);
}

int MPI_Scatter(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf, int rcount,
                MPI_Datatype rtype, int root, MPI_Comm comm)
{
  int me, np;
  PMPI_Comm_rank(comm, &me);
  PMPI_Comm_size(comm, &np);
  tally(C_SCATTER, me == root ? bytes_of(scount, stype) * np : 0);
  return PMPI_Scatter(sbuf, scount, stype, rbuf, rcount, rtype, root, comm);
}

int MPI_Scatterv(const void *sbuf, const int *scounts, const int *displs, MPI_Datatype stype,
                 void *rbuf, int rcount, MPI_Datatype rtype, int root, MPI_Comm comm)
{
  int me, np;
  long long b = 0;
  PMPI_Comm_rank(comm, &me);
  PMPI_Comm_size(comm, &np);
  if (me == root)
    for (int r = 0; r < np; r++) b += bytes_of(scounts[r], stype);
  tally(C_SCATTERV, b);
  return PMPI_Scatterv(sbuf, scounts, displs, stype, rbuf, rcount, rtype, root, comm);
}

int MPI_Alltoall(const void *sbuf, int scount, MPI_Datatype stype, void *rbuf, int rcount,
                 MPI_Datatype rtype, MPI_Comm comm)
{
  int np;
  PMPI_Comm_size(comm, &np);
  tally(C_ALLTOALL, bytes_of(scount, stype) * np);
  return PMPI_Alltoall(sbuf, scount, stype, rbuf, rcount, rtype, comm);
}

int MPI_Alltoallv(const void *sbuf, const int *scounts, const int *sdispls, MPI_Datatype stype,
                  void *rbuf, const int *rcounts, const int *rdispls, MPI_Datatype rtype,
                  MPI_Comm comm)
{
  int np;
  long long b = 0;
  PMPI_Comm_size(comm, &np);
  for (int r = 0; r < np; r++) b += bytes_of(scounts[r], stype);
  tally(C_ALLTOALLV, b);
  return PMPI_Alltoallv(sbuf, scounts, sdispls, stype, rbuf, rcounts, rdispls, rtype, comm);
}

int MPI_Scan(const void *sbuf, void *rbuf, int count, MPI_Datatype type, MPI_Op op, MPI_Comm comm)
{
  tally(C_SCAN, bytes_of(count, type));
  return PMPI_Scan(sbuf, rbuf, count, type, op, comm);
}

static long peak_rss_kb(void)
{
  FILE *f = fopen("/proc/self/status", "r");
  char line[256];
  long kb = -1;
  if (!f) return -1;
  while (fgets(line, sizeof line, f))
    if (strncmp(line, "VmHWM:", 6) == 0) kb = strtol(line + 6, NULL, 10);
  fclose(f);
  return kb;
}

int MPI_Finalize(void)
{
  const char *prefix = getenv("MPICOUNT_OUT");
  int me;
  PMPI_Comm_rank(MPI_COMM_WORLD, &me);
  if (prefix) {
    char path[4096];
    snprintf(path, sizeof path, "%s.%d", prefix, me);
    FILE *f = fopen(path, "w");
    if (f) {
      for (int c = 0; c < C_N; c++)
        if (ncalls[c]) fprintf(f, "%s %lld %lld\n", names[c], ncalls[c], nbytes[c]);
      struct rusage ru;
      getrusage(RUSAGE_SELF, &ru);
      fprintf(f, "VmHWM %ld\n", peak_rss_kb());
      fprintf(f, "CPU %.6f\n", ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec +
                                    1e-6 * ru.ru_stime.tv_usec);
      fclose(f);
    }
  }
  return PMPI_Finalize();
}
