/// \file checkpoint.hpp
/// \brief Checkpoints: everything a run needs to continue as if it had never stopped, in one HDF5
/// file written collectively and renamed into place only when complete (write, then rename), so
/// a crash while writing leaves the previous checkpoint intact.
///
/// Layout: /particles/{x,y,u,v,p,nx,ny} (float64), /particles/{gid,link,body,kind} (int64), in
/// rank order, with /particles/rank_count (owned particles per writing rank); /state holds the
/// run's named values (attributes for scalars and strings, datasets for arrays), chosen by the
/// application. Attribute /format = "cpm-petsc checkpoint 1".
/// Collective on the communicator.
#pragma once
#include <cpm/particles/particle_store.hpp>
#include <map>
#include <string>
#include <vector>

namespace cpm::io {

/// Named values of a run's state beyond the particles (counters, clocks, probe memories, the case).
struct RunState {
  std::map<std::string, double> reals;
  std::map<std::string, long long> ints;
  std::map<std::string, std::string> strings;
  std::map<std::string, std::vector<double>> real_arrays;
  std::map<std::string, std::vector<long long>> int_arrays;
};

struct CheckpointOptions {
  /// Testing only: SIGKILL this process after the data are written to the temporary file and
  /// before the rename (the crash-while-writing test).
  bool kill_before_rename = false;
};

/// \brief Write owned particles and the state (the same on every rank) to `path`. Collective.
PetscErrorCode write_checkpoint(MPI_Comm comm, const std::string &path, const particles::ParticleStore &ps, const RunState &state,
                                const CheckpointOptions &opt = {});

/// \brief Read the state and the number of ranks that wrote the checkpoint. Every rank reads.
/// Fails collectively with the file named if it is missing or not a checkpoint. Collective.
PetscErrorCode read_checkpoint_state(MPI_Comm comm, const std::string &path, RunState *state, int *ranks_written);

/// \brief Particles of a checkpoint: with own_slice, rank r gets exactly the particles rank r
/// wrote, in their order (the written rank count must equal the communicator's); otherwise every
/// rank gets all of them, in file order. Collective.
PetscErrorCode read_checkpoint_particles(MPI_Comm comm, const std::string &path, bool own_slice, std::vector<particles::ParticleRecord> *out);

} // namespace cpm::io
