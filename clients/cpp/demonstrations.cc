#include "clients/cpp/demonstrations.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "core/files.h"
#include "proto/message_conversion.h"
#include "proto/policy_conversion.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace {

const EnvSpec& FindSpec(const EnvList& list, const std::string& env_id) {
  for (const EnvSpec& spec : list.envs) {
    if (spec.id == env_id) return spec;
  }
  std::string known;
  for (const EnvSpec& spec : list.envs) known += (known.empty() ? "" : ", ") + spec.id;
  throw NotFound("unknown env id '" + env_id + "'; known envs: " + known);
}

// generous: the server runs well over 100 simulated seconds per wall second
double CallTimeout(const Client& client, int episodes, double duration_s) {
  return client.timeout_s() + episodes * duration_s / 100.0;
}

namespace fs = std::filesystem;

std::string Serialize(const google::protobuf::Message& message) {
  // deterministic: map fields (options) in key order, so that fingerprints
  // of the same job compare equal
  std::string bytes;
  google::protobuf::io::StringOutputStream stream(&bytes);
  google::protobuf::io::CodedOutputStream coded(&stream);
  coded.SetSerializationDeterministic(true);
  message.SerializeToCodedStream(&coded);
  coded.Trim();
  return bytes;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The journal file of episode k: "episode-%08d.pb", a DemonstrateReply
// holding that episode alone (first_episode = k, the spec).
std::string EpisodeFileName(int k) {
  char name[32];
  std::snprintf(name, sizeof(name), "episode-%08d.pb", k);
  return name;
}

// Journals every episode of `reply` as its own file, each written
// atomically: a kill loses no episode the client has received.
void JournalEpisodes(const fs::path& dir, const v1::DemonstrateReply& reply) {
  v1::DemonstrateReply one;
  *one.mutable_spec() = reply.spec();
  for (int i = 0; i < reply.episodes_size(); ++i) {
    const int k = static_cast<int>(reply.first_episode()) + i;
    one.set_first_episode(static_cast<uint32_t>(k));
    one.clear_episodes();
    *one.add_episodes() = reply.episodes(i);
    WriteFileAtomically((dir / EpisodeFileName(k)).string(), Serialize(one), "collect journal");
  }
}

// With a journal, a request holds at most as many episodes as the server
// runs at once (ListEnvs' Limits.threads): a kill of the client or the
// server loses at most the episodes running at that moment, and the split
// changes no episode (episode k is seeded seed + k in any request).
int JournalRequestEpisodes(const v1::Limits& limits) {
  return std::max<int>(1, static_cast<int>(limits.threads()));
}

// The journal needs its dataset's directory: checked before any request.
void CheckJournalParent(const fs::path& dir) {
  std::error_code error;
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, error)) {
    throw InvalidArgument("the directory " + parent.string() +
                          " of the dataset does not exist; create it or choose another --out");
  }
}

// A fresh journal: the directory (replacing another job's) and job.pb.
void StartJournal(const fs::path& dir, const std::string& fingerprint) {
  std::error_code error;
  fs::remove_all(dir, error);
  CheckJournalParent(dir);
  if (!fs::create_directory(dir, error) && error) {
    throw InvalidArgument("cannot create the collection journal " + dir.string() + ": " +
                          error.message());
  }
  WriteFileAtomically((dir / "job.pb").string(), fingerprint, "collect journal");
}

// What a journal directory holds for the job `fingerprint`.
struct JournalState {
  bool ours = false;       // job.pb is this job's: new episodes go there
  bool other_job = false;  // job.pb is another job's (replaced at the first reply)
  std::vector<v1::DemonstrateReply> chunks;  // its complete episodes from the job's first, in order
};

// Reads the journal in `dir` without changing it but for removing
// interrupted writes of this job's: a job the server refuses leaves no
// journal behind, and another job's stays until this one's first reply.
JournalState LoadJournal(const fs::path& dir, const std::string& fingerprint, int first_episode) {
  JournalState state;
  std::error_code error;
  if (!fs::exists(dir / "job.pb", error)) return state;
  if (ReadFile(dir / "job.pb") != fingerprint) {
    state.other_job = true;
    return state;
  }
  state.ours = true;
  // the complete episodes, from the job's first on without a gap
  std::map<int, fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    int first = 0;
    if (name.size() == 19 && std::sscanf(name.c_str(), "episode-%8d.pb", &first) == 1) {
      files[first] = entry.path();
    } else if (name.find(".tmp") != std::string::npos) {
      fs::remove(entry.path(), error);  // an interrupted write
    }
  }
  int next = first_episode;
  for (const auto& [first, path] : files) {
    if (first < first_episode) continue;
    v1::DemonstrateReply chunk;
    if (first != next || !chunk.ParseFromString(ReadFile(path)) ||
        chunk.first_episode() != static_cast<uint32_t>(first) || chunk.episodes_size() == 0) {
      break;
    }
    next += chunk.episodes_size();
    state.chunks.push_back(std::move(chunk));
  }
  return state;
}

}  // namespace

std::string JournalDirFor(const std::string& out_dir) {
  fs::path path = fs::path(out_dir).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();
  return path.string() + ".journal";
}

void RemoveJournal(const std::string& journal_dir) {
  std::error_code error;
  fs::remove_all(journal_dir, error);
}

Demonstrations CollectDemonstrations(Client* client, const DemonstrationJob& job,
                                     const EpisodeSink& sink) {
  // check the job before the first request
  if (job.episodes < 1) {
    throw InvalidArgument("--episodes must be at least 1, got " + std::to_string(job.episodes));
  }
  if (!(job.duration_s > 0) || !std::isfinite(job.duration_s)) {
    throw InvalidArgument("--duration must be a positive number of seconds");
  }
  v1::Demonstrate::InitMode mode = v1::Demonstrate::INIT_FIXED;
  if (job.init == "random") {
    mode = v1::Demonstrate::INIT_RANDOM;
  } else if (job.init == "explicit") {
    mode = v1::Demonstrate::INIT_EXPLICIT;
    if (job.initial_states.size() != 1 &&
        job.initial_states.size() != static_cast<size_t>(job.episodes)) {
      throw InvalidArgument("init explicit needs one initial state or one per episode");
    }
  } else if (job.init != "fixed") {
    throw InvalidArgument("--init must be fixed or random, got '" + job.init + "'");
  }
  if (job.first_episode < 0) throw InvalidArgument("first_episode must be at least 0");
  const EnvList list = client->ListEnvs();
  const EnvSpec& spec = FindSpec(list, job.env_id);

  // episodes per request: within --max-episodes and the message size
  const double values_per_step = spec.observation_space.dim() + 2.0 * spec.action_space.dim() + 1 +
                                 spec.state_dim + 0.25 +
                                 (job.pupil != nullptr ? 0.125 : 0.0);  // acted_by
  const double episode_steps = std::ceil(job.duration_s / spec.dt);
  const double episode_bytes = 8.0 * values_per_step * episode_steps;
  int chunk = job.episodes_per_request;
  if (chunk <= 0) {
    // the reply within half a message (and the replies in flight), the
    // steps within --max-request-steps (limits of 0: an older server)
    double room = static_cast<double>(list.limits.max_message_bytes());
    if (list.limits.max_reply_bytes_in_flight() > 0) {
      room = std::min(room, static_cast<double>(list.limits.max_reply_bytes_in_flight()));
    }
    // several servers: two requests in flight on each (docs/design.md §11.10)
    const double share = client->num_endpoints() > 1 ? 0.25 : 0.5;
    const int by_size = static_cast<int>(std::min(1e9, share * room / episode_bytes));
    const double max_steps = list.limits.max_request_steps() > 0
                                 ? static_cast<double>(list.limits.max_request_steps())
                                 : 1e18;
    const int by_steps = static_cast<int>(std::min(1e9, max_steps / episode_steps));
    const int threads = std::max<int>(1, list.limits.threads());
    chunk = std::min({std::max(by_size, 1), std::max(by_steps, 1),
                      static_cast<int>(list.limits.max_episodes()), std::max(2 * threads, 4)});
  }
  chunk = std::max(1, chunk);

  // the request of episodes [first, first + n) (global indices), the options
  // with the pupil's observation convention (docs/design.md §7.4)
  const Options options =
      job.pupil != nullptr
          ? WithObservationConvention(job.pupil->observation_options, job.options, "the pupil")
          : job.options;
  const int begin = job.first_episode, end = job.first_episode + job.episodes;
  const auto make_request = [&](int first, int n) {
    v1::Request request;
    v1::Demonstrate* d = request.mutable_demonstrate();
    d->set_env_id(job.env_id);
    OptionsToWire(options, d->mutable_options());
    d->set_teacher_id(job.teacher_id);
    OptionsToWire(job.teacher_options, d->mutable_teacher_options());
    d->set_episodes(static_cast<uint32_t>(n));
    d->set_seed(job.seed);
    d->set_init_mode(mode);
    if (mode == v1::Demonstrate::INIT_EXPLICIT) {
      for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd& s =
            job.initial_states[job.initial_states.size() == 1 ? 0 : first - begin + i];
        d->add_initial_states()->mutable_values()->Assign(s.data(), s.data() + s.size());
      }
    }
    d->set_duration_s(job.duration_s);
    d->set_first_episode(static_cast<uint32_t>(first));
    // the pupil and beta only when set: plain jobs stay today's requests
    if (job.pupil != nullptr) PolicyToWire(*job.pupil, d->mutable_pupil());
    if (job.pupil != nullptr || job.beta != 1.0) d->set_beta(job.beta);
    return request;
  };

  Demonstrations out;
  out.env_max_episode_steps = spec.max_episode_steps;
  int received = 0;  // episodes of the job so far
  bool have_spec = false;
  // The reply's episodes in order. With `owned` (the reply itself, ours to
  // change) each episode's wire arrays are freed once it is converted, so
  // that the next episode's matrices reuse that memory rather than fresh
  // pages (a first touch of a page costs ~10 us on small VMs: ~10 ms for a
  // 4 MB reply).
  const auto add_episodes = [&](const v1::DemonstrateReply& r, v1::DemonstrateReply* owned) {
    if (!have_spec) out.spec = EnvSpecFromWire(r.spec());
    have_spec = true;
    for (int i = 0; i < r.episodes_size() && received < job.episodes; ++i) {
      Trajectory t = TrajectoryFromWire(r.episodes(i), out.spec.observation_space.dim(),
                                        out.spec.action_space.dim(), out.spec.state_dim);
      if (owned != nullptr) v1::Episode().Swap(owned->mutable_episodes(i));
      if (sink) {
        sink(begin + received, std::move(t));
      } else {
        out.episodes.push_back(std::move(t));
      }
      ++received;
    }
  };
  int resume_at = begin;
  const fs::path journal = job.journal_dir;
  std::string fingerprint;
  bool journal_ours = false, journal_other_job = false;
  if (!job.journal_dir.empty()) {
    CheckJournalParent(journal);
    // the fingerprint: the whole job as one request (all episodes, all starts)
    v1::Request whole = make_request(begin, job.episodes);
    fingerprint = Serialize(whole);
    JournalState state = LoadJournal(journal, fingerprint, begin);
    journal_ours = state.ours;
    journal_other_job = state.other_job;
    for (v1::DemonstrateReply& chunk : state.chunks) add_episodes(chunk, &chunk);
    out.resumed_episodes = received;
    resume_at = begin + received;
    if (received > 0 && job.progress) {
      std::fprintf(stderr, "demonstrate: resuming after %d/%d complete episodes (journal %s)\n",
                   received, job.episodes, journal.c_str());
    }
  }

  // with a journal, requests of the episodes the server runs at once
  if (!job.journal_dir.empty() && job.episodes_per_request <= 0) {
    chunk = std::min(chunk, JournalRequestEpisodes(list.limits));
  }
  // several servers: at least two requests each, two in flight on each
  // (docs/design.md §11.10); the split changes no episode
  const int servers = client->num_endpoints();
  if (servers > 1 && job.episodes_per_request <= 0) {
    chunk = std::min(chunk, std::max(1, (end - resume_at + 2 * servers - 1) / (2 * servers)));
  }
  const auto start = std::chrono::steady_clock::now();
  SpreadJob spread;
  spread.count = (end - resume_at + chunk - 1) / chunk;
  const auto episodes_of = [&](int i) { return std::min(chunk, end - resume_at - i * chunk); };
  spread.request = [&](int i) { return make_request(resume_at + i * chunk, episodes_of(i)); };
  spread.timeout_s = [&](int i) { return CallTimeout(*client, episodes_of(i), job.duration_s); };
  spread.per_server = servers > 1 ? 2 : 1;
  // a reply: journalled, converted (freeing its arrays when `owned`), reported
  const auto on_reply = [&](const v1::Reply& reply, v1::Reply* owned, int server) {
    const v1::DemonstrateReply& r = reply.demonstrate();
    if (!job.journal_dir.empty()) {
      // the journal starts with the server's first answer: a job it refuses
      // leaves none (and another job's journal stays as it was)
      if (!journal_ours) {
        if (journal_other_job && job.progress) {
          std::fprintf(stderr, "demonstrate: %s is the journal of another job; starting over\n",
                       journal.c_str());
        }
        StartJournal(journal, fingerprint);
        journal_ours = true;
      }
      JournalEpisodes(journal, r);
    }
    add_episodes(r, owned != nullptr ? owned->mutable_demonstrate() : nullptr);
    if (job.progress) {
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "demonstrate: %d/%d episodes (%.1f s)%s%s\n", received, job.episodes,
                   wall, servers > 1 ? " from " : "",
                   servers > 1 ? client->endpoint(server).c_str() : "");
    }
  };
  if (servers > 1) {
    spread.on_reply = [&](int, const v1::Reply& reply, int server) {
      on_reply(reply, nullptr, server);
    };
    client->CallSpread(spread);
    return out;
  }
  // one server: one request after the other (as CallSpread does), each
  // parsed into a reply of ours
  v1::Reply reply;
  for (int i = 0; i < spread.count; ++i) {
    v1::Request request = spread.request(i);
    client->CallInto(&request, &reply, spread.timeout_s(i));
    on_reply(reply, &reply, 0);
  }
  return out;
}

int ProtocolEpisodesOnServer(Client* client, const std::string& env_id,
                             const std::string& protocol) {
  const ExecutionProtocol p = ParseExecutionProtocol(protocol.empty() ? "grid36" : protocol);
  if (!p.grid) return p.episodes;
  return static_cast<int>(FindSpec(client->ListEnvs(), env_id).execution_grid.size());
}

v1::EvaluateReply EvaluateOnServer(Client* client, const EvaluationJob& job) {
  if (job.first_episode < 0 || job.episodes < 0) {
    throw InvalidArgument("an evaluation's first_episode and episodes must be at least 0");
  }
  // the request of episodes [first, first + n) (n 0: the rest), the options
  // with the policy's observation convention (docs/design.md §7.4)
  const Options options =
      job.policy != nullptr
          ? WithObservationConvention(job.policy->observation_options, job.options, "the policy")
          : job.options;
  const auto make_request = [&](int first, int n) {
    v1::Request request;
    v1::Evaluate* e = request.mutable_evaluate();
    e->set_env_id(job.env_id);
    OptionsToWire(options, e->mutable_options());
    if (job.policy != nullptr) {
      PolicyToWire(*job.policy, e->mutable_policy());
    } else {
      e->set_teacher_id(job.teacher_id);
    }
    OptionsToWire(job.teacher_options, e->mutable_teacher_options());
    e->set_protocol(job.protocol);
    e->set_seed(job.seed);
    e->set_duration_s(job.duration_s);
    e->set_return_trajectories(job.return_trajectories);
    e->set_first_episode(static_cast<uint32_t>(first));
    e->set_episodes(static_cast<uint32_t>(n));
    return request;
  };
  const double duration = job.duration_s > 0 ? job.duration_s : 60.0;
  const int servers = client->num_endpoints();
  if (servers <= 1) {
    return client
        ->Call(make_request(job.first_episode, job.episodes), CallTimeout(*client, 100, duration))
        .evaluate();
  }

  // several servers: the range cut into two blocks per server, two in flight
  // on each (docs/design.md §11.10); every episode keeps its seed and start
  const int total = ProtocolEpisodesOnServer(client, job.env_id, job.protocol);
  const int begin = job.first_episode;
  const int end = job.episodes > 0 ? begin + job.episodes : total;
  if (begin >= end || end > total) {
    // the server's own message for a range outside the protocol
    return client
        ->Call(make_request(job.first_episode, job.episodes), CallTimeout(*client, 100, duration))
        .evaluate();
  }
  const int chunk = std::max(1, (end - begin + 2 * servers - 1) / (2 * servers));
  v1::EvaluateReply out;
  SpreadJob spread;
  spread.count = (end - begin + chunk - 1) / chunk;
  const auto episodes_of = [&](int i) { return std::min(chunk, end - begin - i * chunk); };
  spread.request = [&](int i) { return make_request(begin + i * chunk, episodes_of(i)); };
  spread.timeout_s = [&](int i) { return CallTimeout(*client, episodes_of(i), duration); };
  spread.per_server = 2;
  spread.on_reply = [&](int, const v1::Reply& reply, int) {
    const v1::EvaluateReply& r = reply.evaluate();
    out.set_protocol(r.protocol());
    out.set_episodes(out.episodes() + r.episodes());
    out.set_successes(out.successes() + r.successes());
    for (const v1::EpisodeOutcome& o : r.outcomes()) *out.add_outcomes() = o;
  };
  client->CallSpread(spread);
  out.set_success_rate(out.episodes() == 0 ? 0.0
                                           : static_cast<double>(out.successes()) / out.episodes());
  return out;
}

}  // namespace demogym
