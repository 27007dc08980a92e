// Client side of Demonstrate and Evaluate (docs/design.md §2, §6, §8): a
// demonstration job split into requests the server accepts, with progress
// on stderr, and the server-side execution protocol.
#ifndef DEMOGYM_CLIENTS_CPP_DEMONSTRATIONS_H_
#define DEMOGYM_CLIENTS_CPP_DEMONSTRATIONS_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "core/options.h"
#include "core/trajectory.h"
#include "envs/common/env.h"
#include "learners/policy_file.h"
#include "proto/demogym.pb.h"

namespace demogym {

struct DemonstrationJob {
  std::string env_id;
  Options options;  // env options (noise levels, ...)
  std::string teacher_id;
  Options teacher_options;
  int episodes = 1;
  uint64_t seed = 0;  // episode k is seeded seed + k
  // A shard of a larger job (docs/design.md §6.5): this job's episodes are
  // episodes [first_episode, first_episode + episodes) of it, each seeded and
  // started by its global index k, so the data do not depend on the split.
  int first_episode = 0;
  std::string init = "fixed";                   // fixed | random | explicit
  std::vector<Eigen::VectorXd> initial_states;  // explicit: one, or one per episode
  double duration_s = 50.0;
  // DAgger: a pupil in the loop (teachers/common/mixing.h). At every step the
  // teacher's action is executed with probability beta, else the pupil's;
  // teacher_actions stay the teacher's labels and each episode's acted_by
  // says who acted. No pupil: beta must be 1 (plain demonstrations).
  std::shared_ptr<const Policy> pupil;
  double beta = 1.0;
  int episodes_per_request = 0;  // 0: chosen from the server's limits
  bool progress = true;          // a line per request on stderr
  // Resumable jobs: with a directory, every episode received is written
  // there as its own file (episode-<k>.pb, atomically, beside job.pb, the
  // job's fingerprint) and a job started again with the same fingerprint
  // resumes after the last complete episode; a different job's journal is
  // discarded. The journal is made (or another job's replaced) at the
  // server's first reply, so a job the server refuses leaves none behind.
  // With a journal and episodes_per_request 0, a request holds at
  // most the server's threads episodes, so that a kill loses only the
  // episodes running then. The split changes no episode (episode k is seeded
  // seed + k). The caller removes the journal (RemoveJournal) once the
  // dataset is written.
  std::string journal_dir;
};

// The journal directory of a dataset written to `out_dir`: "<out_dir>.journal".
std::string JournalDirFor(const std::string& out_dir);
// Removes a journal directory; a missing one is fine.
void RemoveJournal(const std::string& journal_dir);

struct Demonstrations {
  EnvSpec spec;  // as Demonstrate ran it: max_episode_steps = the job's duration
  // the env's own max_episode_steps (ListEnvs; Demonstrate refuses the option)
  int env_max_episode_steps = 0;
  std::vector<Trajectory> episodes;  // empty when streamed to a sink
  int resumed_episodes = 0;          // the job's first this many came from the journal
};

// Streaming: receives every episode of the job in order (global index k,
// the episode), journalled ones first; the caller writes it out
// (DatasetWriter) and memory holds only a request's episodes.
using EpisodeSink = std::function<void(int k, Trajectory&& episode)>;

// Runs the job in as many Demonstrate requests as the server's limits need.
// Bad jobs fail before the first request (InvalidArgument) or with the
// server's error.
// With a `sink`, episodes go to it and Demonstrations.episodes stays empty.
Demonstrations CollectDemonstrations(Client* client, const DemonstrationJob& job,
                                     const EpisodeSink& sink = nullptr);

struct EvaluationJob {
  std::string env_id;
  Options options;
  std::shared_ptr<const Policy> policy;  // the controller: a policy, or else
  std::string teacher_id;                // a teacher
  Options teacher_options;
  std::string protocol = "grid36";
  uint64_t seed = 1000000;  // fresh sensor-noise seeds, apart from collect's
  double duration_s = 0;    // 0: the env's default episode length
  bool return_trajectories = false;
  // A range of the protocol's episode list (docs/design.md §2, §6.5):
  // episodes [first_episode, first_episode + episodes), each seeded and
  // started as in the whole run, with global indices; episodes 0: the rest.
  int first_episode = 0;
  int episodes = 0;
};

// The length of `protocol`'s episode list for `env_id` on the client's
// servers: N for random:N,SEED, the env's execution grid (ListEnvs) for
// grid36. InvalidArgument for an unknown protocol, NotFound for an unknown env.
int ProtocolEpisodesOnServer(Client* client, const std::string& env_id,
                             const std::string& protocol);

// Runs the job's episodes (its range, or the whole protocol) server-side.
// With several endpoints the episodes are split into ranges spread over the
// servers (Client::CallSpread, docs/design.md §11.10) and the replies joined
// in episode order: the reply equals the one-server reply.
v1::EvaluateReply EvaluateOnServer(Client* client, const EvaluationJob& job);

}  // namespace demogym

#endif  // DEMOGYM_CLIENTS_CPP_DEMONSTRATIONS_H_
