#include "learners/dataset.h"

#include <fcntl.h>
#include <hdf5.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/status.h"
#include "learners/gymnasium_spec.h"

static_assert(sizeof(hid_t) == sizeof(int64_t), "DatasetWriter keeps a hid_t in an int64_t");

namespace demogym {
namespace fs = std::filesystem;
namespace {

constexpr const char* kMinariVersion = "0.5.1";
// DatasetWriter starts the disk's writeback after this many bytes appended
constexpr int64_t kWritebackBytes = 8 << 20;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// HDF5 prints its whole error stack to stderr on every failed call unless
// told not to; our errors say what failed instead (docs/design.md §6). The
// library is built thread-safe, where each thread has its own error stack and
// with it its own printing setting: once per thread that opens a file.
void QuietHdf5() {
  thread_local bool quiet = false;
  if (!quiet) H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  quiet = true;
}

// The innermost message of this thread's HDF5 error stack (e.g. "truncated
// file: eof = 5632, ..."), empty when there is none.
std::string LastHdf5Error() {
  std::string innermost;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* error, void* out) -> herr_t {
        if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &innermost);
  return innermost;
}

// " (HDF5: <innermost message>)", or nothing
std::string Hdf5Detail() {
  const std::string detail = LastHdf5Error();
  return detail.empty() ? std::string() : " (HDF5: " + detail + ")";
}

// hid_t owner that closes with the right H5*close. The first constructor
// throws Internal on a failed call (writing); the second leaves the check to
// the caller (reading, where a failure is a damaged file: ok()).
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id_ < 0) throw Internal("HDF5 failed to " + what + Hdf5Detail());
  }
  H5Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw Internal("HDF5 failed to " + what + Hdf5Detail());
}

// Where a read is: the file and the episode group ("episode_3"; empty for
// the file itself). Damaged() is the InvalidArgument for what is wrong
// there, with what to do about it.
struct ReadPlace {
  std::string file;
  std::string episode;
};

Error Damaged(const ReadPlace& at, const std::string& what) {
  return InvalidArgument(at.file + ": " + (at.episode.empty() ? "" : at.episode + ": ") + what +
                         "; the dataset is incomplete or damaged: collect it again (demogym "
                         "collect), or this is not a demogym/Minari dataset");
}

hid_t BoolType() {
  // h5py's representation of numpy bool
  hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
  int8_t v = 0;
  H5Tenum_insert(t, "FALSE", &v);
  v = 1;
  H5Tenum_insert(t, "TRUE", &v);
  return t;
}

// Creation properties without HDF5's object timestamps, so that the same
// dataset gives the same file bytes (a resumed collect equals an
// uninterrupted one byte for byte). `cls`: H5P_FILE_CREATE, H5P_GROUP_CREATE
// or H5P_DATASET_CREATE.
hid_t UntimedCreationProperties(hid_t cls) {
  const hid_t plist = H5Pcreate(cls);
  if (plist >= 0 && H5Pset_obj_track_times(plist, false) < 0) {
    H5Pclose(plist);
    return -1;
  }
  return plist;
}

void WriteArray(hid_t group, const char* name, const EpisodeArrays::Array& a, hid_t dcpl) {
  hsize_t dims[2] = {static_cast<hsize_t>(a.rows), static_cast<hsize_t>(a.cols)};
  H5Handle space(H5Screate_simple(a.as_vector ? 1 : 2, dims, nullptr), H5Sclose,
                 std::string("describe ") + name);
  H5Handle set(H5Dcreate2(group, name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl, H5P_DEFAULT),
               H5Dclose, std::string("create ") + name);
  if (a.rows * a.cols > 0) {
    Check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()),
          std::string("write ") + name);
  }
}

// 0/1 bytes as h5py's bool (the enum's int8 values are the same bytes)
void WriteFlags(hid_t group, const char* name, const std::vector<uint8_t>& flags, hid_t dcpl) {
  hsize_t dims[1] = {flags.size()};
  H5Handle type(BoolType(), H5Tclose, "make the bool type");
  H5Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose, std::string("describe ") + name);
  H5Handle set(H5Dcreate2(group, name, type.get(), space.get(), H5P_DEFAULT, dcpl, H5P_DEFAULT),
               H5Dclose, std::string("create ") + name);
  if (!flags.empty()) {
    Check(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, flags.data()),
          std::string("write ") + name);
  }
}

// 0/1 per step as unsigned 8-bit integers (numpy uint8 under h5py)
void WriteBytes(hid_t group, const char* name, const std::vector<uint8_t>& values, hid_t dcpl) {
  hsize_t dims[1] = {values.size()};
  H5Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose, std::string("describe ") + name);
  H5Handle set(H5Dcreate2(group, name, H5T_STD_U8LE, space.get(), H5P_DEFAULT, dcpl, H5P_DEFAULT),
               H5Dclose, std::string("create ") + name);
  if (!values.empty()) {
    Check(H5Dwrite(set.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          std::string("write ") + name);
  }
}

void WriteScalarAttribute(hid_t object, const char* name, hid_t type, const void* value) {
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "describe an attribute");
  H5Handle attr(H5Acreate2(object, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  Check(H5Awrite(attr.get(), type, value), std::string("write attribute ") + name);
}

void WriteVectorAttribute(hid_t object, const char* name, const std::vector<double>& v) {
  hsize_t dims[1] = {static_cast<hsize_t>(v.size())};
  H5Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose, "describe an attribute");
  H5Handle attr(H5Acreate2(object, name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, std::string("create attribute ") + name);
  Check(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, v.data()), std::string("write attribute ") + name);
}

// Opens dataset `name` of `group` for reading; Damaged when it is missing
// or cannot be opened.
hid_t OpenDataset(hid_t group, const std::string& name, const ReadPlace& at) {
  const htri_t exists = H5Lexists(group, name.c_str(), H5P_DEFAULT);
  if (exists == 0) throw Damaged(at, "it has no dataset '" + name + "'");
  const hid_t set = exists > 0 ? H5Dopen2(group, name.c_str(), H5P_DEFAULT) : -1;
  if (set < 0) throw Damaged(at, "cannot open dataset '" + name + "'" + Hdf5Detail());
  return set;
}

// The shape of an open dataset (rank 1 or 2; dims[1] = 1 for rank 1).
int DatasetShape(hid_t set, const std::string& name, const ReadPlace& at, hsize_t dims[2]) {
  H5Handle space(H5Dget_space(set), H5Sclose);
  const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0) throw Damaged(at, "cannot read the shape of dataset '" + name + "'" + Hdf5Detail());
  if (rank < 1 || rank > 2) {
    throw Damaged(at, "dataset '" + name + "' has " + std::to_string(rank) +
                          " dimensions; expected a 1-D or 2-D array");
  }
  dims[1] = 1;
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  return rank;
}

// A 1-D or 2-D float array into `a` (a 1-D one as rows of `cols_if_vector`).
void ReadArray(hid_t group, const std::string& name, int cols_if_vector, const ReadPlace& at,
               EpisodeArrays::Array* a) {
  H5Handle set(OpenDataset(group, name, at), H5Dclose);
  hsize_t dims[2] = {0, 1};
  const int rank = DatasetShape(set.get(), name, at, dims);
  const hsize_t cols = rank == 1 ? static_cast<hsize_t>(std::max(cols_if_vector, 1)) : dims[1];
  if (rank == 1 && dims[0] % cols != 0) {
    throw Damaged(at, "dataset '" + name + "' has " + std::to_string(dims[0]) +
                          " values, not a whole number of rows of " + std::to_string(cols));
  }
  a->rows = static_cast<int64_t>(rank == 1 ? dims[0] / cols : dims[0]);
  a->cols = static_cast<int64_t>(cols);
  a->as_vector = false;
  a->values.resize(a->rows * a->cols);
  if (!a->values.empty() &&
      H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a->values.data()) < 0) {
    throw Damaged(at, "cannot read dataset '" + name + "' as numbers" + Hdf5Detail());
  }
}

// a 1-D array of bools or small integers, as 0/1 bytes; h5py's bools are
// read as they are (no conversion), other types converted to int8
void ReadFlags(hid_t group, const std::string& name, const ReadPlace& at,
               std::vector<uint8_t>* values) {
  H5Handle set(OpenDataset(group, name, at), H5Dclose);
  hsize_t dims[2] = {0, 1};
  if (DatasetShape(set.get(), name, at, dims) != 1) {
    throw Damaged(at, "dataset '" + name + "' is " + std::to_string(dims[0]) + " x " +
                          std::to_string(dims[1]) + "; expected a 1-D array (one flag per step)");
  }
  H5Handle stored(H5Dget_type(set.get()), H5Tclose);
  if (!stored.ok()) throw Damaged(at, "cannot read the type of dataset '" + name + "'");
  H5Handle bool_type(BoolType(), H5Tclose, "make the bool type");
  values->resize(dims[0]);
  const hid_t memory =
      H5Tequal(stored.get(), bool_type.get()) > 0 ? bool_type.get() : H5T_NATIVE_INT8;
  if (!values->empty() &&
      H5Dread(set.get(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, values->data()) < 0) {
    throw Damaged(at, "cannot read dataset '" + name + "' as flags" + Hdf5Detail());
  }
}

// The attribute `name` of `object`, or -1 when it does not exist; Damaged
// when it exists but cannot be opened.
hid_t OpenAttribute(hid_t object, const char* name, const ReadPlace& at) {
  const htri_t exists = H5Aexists(object, name);
  if (exists == 0) return -1;
  const hid_t a = exists > 0 ? H5Aopen(object, name, H5P_DEFAULT) : -1;
  if (a < 0) throw Damaged(at, std::string("cannot open attribute '") + name + "'" + Hdf5Detail());
  return a;
}

// A scalar attribute of `type` into `value`; false (value untouched) when
// there is none.
bool ReadScalarAttribute(hid_t object, const char* name, hid_t type, const ReadPlace& at,
                         void* value) {
  H5Handle a(OpenAttribute(object, name, at), H5Aclose);
  if (!a.ok()) return false;
  H5Handle space(H5Aget_space(a.get()), H5Sclose);
  if (!space.ok() || H5Sget_simple_extent_npoints(space.get()) != 1 ||
      H5Aread(a.get(), type, value) < 0) {
    throw Damaged(at,
                  std::string("cannot read attribute '") + name + "' as one number" + Hdf5Detail());
  }
  return true;
}

// A float vector attribute into `values`; false (values empty) when there
// is none.
bool ReadVectorAttribute(hid_t object, const char* name, const ReadPlace& at,
                         std::vector<double>* values) {
  values->clear();
  H5Handle a(OpenAttribute(object, name, at), H5Aclose);
  if (!a.ok()) return false;
  H5Handle space(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = space.ok() ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (n >= 0) values->resize(static_cast<size_t>(n));
  if (n < 0 || (n > 0 && H5Aread(a.get(), H5T_NATIVE_DOUBLE, values->data()) < 0)) {
    throw Damaged(at,
                  std::string("cannot read attribute '") + name + "' as numbers" + Hdf5Detail());
  }
  return true;
}

// column-major Eigen <-> row-major arrays
void ToArray(const Eigen::Ref<const Eigen::MatrixXd>& m, bool as_vector, EpisodeArrays::Array* a) {
  a->rows = m.rows();
  a->cols = m.cols();
  a->as_vector = as_vector;
  a->values.resize(m.size());
  Eigen::Map<RowMatrix>(a->values.data(), m.rows(), m.cols()) = m;
}

Eigen::MatrixXd FromArray(const EpisodeArrays::Array& a) {
  return Eigen::Map<const RowMatrix>(a.values.data(), a.rows, a.cols);
}

nlohmann::json SpaceJson(const BoxSpace& s) { return s.ToMinariJson(); }

BoxSpace SpaceFromJson(const nlohmann::json& text) {
  const nlohmann::json j = nlohmann::json::parse(text.get<std::string>());
  const int n = j.at("shape").at(0).get<int>();
  BoxSpace s;
  s.low.resize(n);
  s.high.resize(n);
  auto number = [](const nlohmann::json& v) {
    if (v.is_string()) {
      const std::string t = v.get<std::string>();
      return t == "-inf" ? -std::numeric_limits<double>::infinity()
                         : std::numeric_limits<double>::infinity();
    }
    return v.get<double>();
  };
  for (int i = 0; i < n; ++i) {
    s.low[i] = number(j.at("low").at(i));
    s.high[i] = number(j.at("high").at(i));
  }
  return s;
}

// Episode `i` as group episode_{i} of the open file `f` (docs/design.md §6.1).
void WriteEpisode(hid_t f, int i, const EpisodeArrays& t) {
  H5Handle gcpl(UntimedCreationProperties(H5P_GROUP_CREATE), H5Pclose,
                "make group creation properties");
  H5Handle dcpl(UntimedCreationProperties(H5P_DATASET_CREATE), H5Pclose,
                "make dataset creation properties");
  const std::string name = "episode_" + std::to_string(i);
  H5Handle g(H5Gcreate2(f, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
             "create group " + name);
  WriteArray(g.get(), "observations", t.observations, dcpl.get());
  WriteArray(g.get(), "actions", t.actions, dcpl.get());
  WriteArray(g.get(), "rewards", t.rewards, dcpl.get());
  WriteFlags(g.get(), "terminations", t.terminations, dcpl.get());
  WriteFlags(g.get(), "truncations", t.truncations, dcpl.get());
  H5Handle infos(H5Gcreate2(g.get(), "infos", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
                 "create group infos");
  WriteArray(infos.get(), "teacher_action", t.teacher_action, dcpl.get());
  if (!t.acted_by.empty()) WriteBytes(infos.get(), "acted_by", t.acted_by, dcpl.get());
  const int64_t id = i, steps = t.rewards.rows;
  WriteScalarAttribute(g.get(), "id", H5T_NATIVE_INT64, &id);
  WriteScalarAttribute(g.get(), "total_steps", H5T_NATIVE_INT64, &steps);
  if (t.seed <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
    const int64_t seed = static_cast<int64_t>(t.seed);
    WriteScalarAttribute(g.get(), "seed", H5T_NATIVE_INT64, &seed);
  } else {
    WriteScalarAttribute(g.get(), "seed", H5T_NATIVE_UINT64, &t.seed);
  }
  if (!t.initial_state.empty()) WriteVectorAttribute(g.get(), "initial_state", t.initial_state);
  const int8_t success = t.success;
  WriteScalarAttribute(g.get(), "success", H5T_NATIVE_INT8, &success);
}

void SyncFile(const fs::path& path) {
  FILE* f = fopen(path.c_str(), "rb");
  if (f != nullptr) {
    fsync(fileno(f));
    fclose(f);
  }
}

}  // namespace

int Dataset::total_steps() const {
  int n = 0;
  for (const Trajectory& t : episodes) n += t.steps();
  return n;
}

DatasetWriter::DatasetWriter(const std::string& dir) {
  // the target's parent must exist and be writable
  const fs::path target = fs::absolute(fs::path(dir)).lexically_normal();
  const fs::path parent = target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw InvalidArgument("cannot write dataset " + target.string() + ": directory " +
                          parent.string() + " does not exist; create it first");
  }
  if (access(parent.c_str(), W_OK) != 0) {
    throw InvalidArgument("cannot write dataset " + target.string() + ": directory " +
                          parent.string() + " is not writable; choose another --out");
  }
  if (fs::exists(target) && !fs::is_directory(target)) {
    throw InvalidArgument("cannot write dataset " + target.string() +
                          ": a file of that name exists and is not a dataset directory");
  }

  // stale temp directories of crashed writers are removed
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(target.filename().string() + ".partial-", 0) == 0) fs::remove_all(e.path(), ec);
  }

  // everything goes into a sibling temp directory
  const fs::path temp = parent / (target.filename().string() + ".partial-" +
                                  std::to_string(static_cast<long>(getpid())));
  fs::remove_all(temp, ec);
  if (!fs::create_directories(temp / "data", ec) || ec) {
    throw InvalidArgument("cannot write dataset " + target.string() + ": could not create " +
                          (temp / "data").string() + " (" + ec.message() +
                          "); choose another --out");
  }
  target_ = target.string();
  temp_ = temp.string();
  const fs::path file = temp / "data" / "main_data.hdf5";
  QuietHdf5();
  H5Handle fcpl(UntimedCreationProperties(H5P_FILE_CREATE), H5Pclose,
                "make file creation properties");
  // a small metadata cache: streaming many episodes keeps memory flat (the
  // adaptive cache would grow towards 32 MB); the file bytes do not change
  H5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "make file access properties");
  H5AC_cache_config_t cache;
  cache.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  Check(H5Pget_mdc_config(fapl.get(), &cache), "read the metadata cache configuration");
  cache.set_initial_size = true;
  cache.initial_size = 1 << 20;
  cache.min_size = 1 << 20;
  cache.max_size = 1 << 20;
  cache.incr_mode = H5C_incr__off;
  cache.flash_incr_mode = H5C_flash_incr__off;
  cache.decr_mode = H5C_decr__off;
  Check(H5Pset_mdc_config(fapl.get(), &cache), "limit the metadata cache");
  // Closed objects leave the cache: the cache counts an object header by
  // its ~300 bytes in the file, but a new one holds ~2 KB of decoded
  // messages in memory, so 1 MB of closed headers cost ~9 MB. A closed
  // object is complete, so writing it out at its close gives the same bytes;
  // a smaller cache would not (the root group's index, evicted while it
  // grows, would leave stale names in its freed space).
  Check(H5Pset_evict_on_close(fapl.get(), true), "evict closed objects");
  file_ = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
  if (file_ < 0) {
    fs::remove_all(temp, ec);
    throw Internal("HDF5 failed to create " + file.string() + Hdf5Detail());
  }
}

DatasetWriter::~DatasetWriter() {
  if (file_ >= 0) H5Fclose(file_);
  if (!temp_.empty()) {
    std::error_code ec;
    fs::remove_all(temp_, ec);
  }
}

void DatasetWriter::Append(const Trajectory& t) {
  // the file's row-major arrays, in buffers reused between episodes
  EpisodeArrays& a = scratch_;
  ToArray(t.observations, false, &a.observations);
  ToArray(t.actions, false, &a.actions);
  ToArray(t.rewards, true, &a.rewards);
  ToArray(t.controller_actions, false, &a.teacher_action);
  a.terminations = t.terminations;
  a.truncations = t.truncations;
  a.acted_by = t.acted_by;
  a.seed = t.seed;
  a.initial_state.assign(t.initial_state.data(), t.initial_state.data() + t.initial_state.size());
  a.success = t.success;
  Append(a);
}

void DatasetWriter::Append(const EpisodeArrays& episode) {
  if (file_ < 0) throw Internal("DatasetWriter::Append after Finish");
  WriteEpisode(file_, episodes_, episode);
  ++episodes_;
  total_steps_ += static_cast<int>(episode.rewards.rows);
  // Start the disk writing what is written so far (no wait), so Finish's
  // fsync has only the last part left: the disk works while this writes on.
  // The bytes are the same; only their way to the disk starts earlier.
  unsynced_bytes_ +=
      8 * static_cast<int64_t>(episode.observations.values.size() + episode.actions.values.size() +
                               episode.teacher_action.values.size());
  if (unsynced_bytes_ >= kWritebackBytes) {
    int* fd = nullptr;
    if (H5Fget_vfd_handle(file_, H5P_DEFAULT, reinterpret_cast<void**>(&fd)) >= 0 &&
        fd != nullptr) {
      sync_file_range(*fd, 0, 0, SYNC_FILE_RANGE_WRITE);
    }
    unsynced_bytes_ = 0;
  }
}

void DatasetWriter::Finish(const Dataset& header, const nlohmann::json& extra) {
  if (file_ < 0) throw Internal("DatasetWriter::Finish called twice");
  const fs::path temp = temp_, target = target_;
  Check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush " + (temp / "data/main_data.hdf5").string());
  const herr_t closed = H5Fclose(file_);
  file_ = -1;
  Check(closed, "close " + (temp / "data/main_data.hdf5").string());
  nlohmann::json meta;
  meta["dataset_id"] = header.dataset_id;
  meta["total_episodes"] = episodes_;
  meta["total_steps"] = total_steps_;
  meta["data_format"] = "hdf5";
  meta["observation_space"] = SpaceJson(header.observation_space);
  meta["action_space"] = SpaceJson(header.action_space);
  meta["minari_version"] = kMinariVersion;
  meta["author"] = "demogym";
  meta["algorithm_name"] = header.provenance.value("teacher", std::string("teacher"));
  meta["demogym"] = header.provenance;
  meta["demogym"]["env_id"] = header.env_id;
  if (header.provenance.contains("env_options")) {
    // Gymnasium's EnvSpec of the env with the collect's options, as Minari's
    // recover_environment() reads it (learners/gymnasium_spec.h)
    const nlohmann::json& steps = header.provenance.value("max_episode_steps", nlohmann::json());
    const std::string spec = GymnasiumEnvSpecJson(header.env_id, header.provenance["env_options"],
                                                  steps.is_number() ? steps.get<int>() : 0);
    meta["env_spec"] = spec;
    meta["eval_env_spec"] = spec;
  }
  for (const auto& [key, value] : extra.items()) meta[key] = value;
  std::ofstream out(temp / "data" / "metadata.json");
  out << meta.dump(2) << "\n";
  out.close();
  if (!out) throw Internal("could not write " + (temp / "data" / "metadata.json").string());
  SyncFile(temp / "data" / "main_data.hdf5");
  SyncFile(temp / "data" / "metadata.json");

  // swap it in: one atomic exchange with the old dataset, or a rename
  std::error_code ec;
  if (fs::exists(target)) {
    if (renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
      throw Internal("could not replace " + target.string() + " atomically");
    }
    fs::remove_all(temp, ec);  // now holds the old dataset
  } else {
    fs::rename(temp, target);
  }
  temp_.clear();
}

void WriteDataset(const std::string& dir, const Dataset& d) {
  DatasetWriter writer(dir);
  for (const Trajectory& t : d.episodes) writer.Append(t);
  writer.Finish(d);
}

DatasetReader::DatasetReader(const std::string& dir) : dir_(dir) {
  const fs::path data = fs::path(dir) / "data";
  if (!fs::is_directory(dir)) {
    throw NotFound("dataset directory " + dir + " does not exist (demogym collect writes one)");
  }
  if (!fs::exists(data / "metadata.json") || !fs::exists(data / "main_data.hdf5")) {
    throw InvalidArgument(dir +
                          " is not a Minari-layout dataset: expected data/metadata.json "
                          "and data/main_data.hdf5");
  }
  Dataset& d = header_;
  try {
    std::ifstream in(data / "metadata.json");
    metadata_ = nlohmann::json::parse(in);
    d.dataset_id = metadata_.at("dataset_id").get<std::string>();
    d.observation_space = SpaceFromJson(metadata_.at("observation_space"));
    d.action_space = SpaceFromJson(metadata_.at("action_space"));
    if (metadata_.contains("demogym")) {
      d.provenance = metadata_["demogym"];
      d.env_id = d.provenance.value("env_id", std::string());
    }
    episodes_ = metadata_.value("total_episodes", 0);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument((data / "metadata.json").string() +
                          " is not valid Minari metadata: " + e.what());
  }
  file_path_ = (data / "main_data.hdf5").string();
  QuietHdf5();
  file_ = H5Fopen(file_path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) {
    const std::string detail = Hdf5Detail();
    const bool hdf5 = H5Fis_hdf5(file_path_.c_str()) > 0;
    throw Damaged({file_path_, ""},
                  hdf5 ? "HDF5 cannot open it" + detail : "it is not an HDF5 file" + detail);
  }
}

DatasetReader::~DatasetReader() {
  if (file_ >= 0) H5Fclose(file_);
}

void DatasetReader::Read(int i, EpisodeArrays* out) const {
  QuietHdf5();  // this thread's
  const int obs_dim = header_.observation_space.dim(), act_dim = header_.action_space.dim();
  const std::string name = "episode_" + std::to_string(i);
  const ReadPlace at{file_path_, name};
  const htri_t exists = H5Lexists(file_, name.c_str(), H5P_DEFAULT);
  if (exists == 0) {
    throw Damaged({file_path_, ""}, "metadata.json lists " + std::to_string(episodes_) +
                                        " episodes but " + name + " is missing");
  }
  H5Handle g(exists > 0 ? H5Gopen2(file_, name.c_str(), H5P_DEFAULT) : -1, H5Gclose);
  if (!g.ok()) throw Damaged(at, "cannot open the episode's group" + Hdf5Detail());
  EpisodeArrays& t = *out;
  ReadArray(g.get(), "observations", obs_dim, at, &t.observations);
  ReadArray(g.get(), "actions", act_dim, at, &t.actions);
  ReadArray(g.get(), "rewards", 1, at, &t.rewards);
  if (t.rewards.cols > 1) {  // a 2-D array's first column
    const Eigen::VectorXd first =
        Eigen::Map<const RowMatrix>(t.rewards.values.data(), t.rewards.rows, t.rewards.cols).col(0);
    t.rewards.values.assign(first.data(), first.data() + first.size());
    t.rewards.cols = 1;
  }
  t.rewards.as_vector = true;
  ReadFlags(g.get(), "terminations", at, &t.terminations);
  ReadFlags(g.get(), "truncations", at, &t.truncations);
  t.teacher_action.rows = t.teacher_action.cols = 0;
  t.teacher_action.values.clear();
  t.acted_by.clear();
  const htri_t has_infos = H5Lexists(g.get(), "infos", H5P_DEFAULT);
  if (has_infos != 0) {
    H5Handle infos(has_infos > 0 ? H5Gopen2(g.get(), "infos", H5P_DEFAULT) : -1, H5Gclose);
    if (!infos.ok()) throw Damaged(at, "cannot open its group 'infos'" + Hdf5Detail());
    const ReadPlace in_infos{file_path_, name + "/infos"};
    if (H5Lexists(infos.get(), "teacher_action", H5P_DEFAULT) != 0) {
      ReadArray(infos.get(), "teacher_action", act_dim, in_infos, &t.teacher_action);
    }
    if (H5Lexists(infos.get(), "acted_by", H5P_DEFAULT) != 0) {
      ReadFlags(infos.get(), "acted_by", in_infos, &t.acted_by);
    }
  }
  t.seed = 0;
  ReadScalarAttribute(g.get(), "seed", H5T_NATIVE_UINT64, at, &t.seed);
  ReadVectorAttribute(g.get(), "initial_state", at, &t.initial_state);
  int8_t success = 0;
  ReadScalarAttribute(g.get(), "success", H5T_NATIVE_INT8, at, &success);
  t.success = success != 0;

  // the shapes: T steps, T + 1 observations, the spaces' widths
  const auto shape = [](const EpisodeArrays::Array& a) {
    return std::to_string(a.rows) + " x " + std::to_string(a.cols);
  };
  if (t.observations.cols != obs_dim) {
    throw Damaged(at, "dataset 'observations' is " + shape(t.observations) +
                          "; the observation space has " + std::to_string(obs_dim) + " columns");
  }
  if (t.actions.cols != act_dim) {
    throw Damaged(at, "dataset 'actions' is " + shape(t.actions) + "; the action space has " +
                          std::to_string(act_dim) + " columns");
  }
  const int64_t steps = t.actions.rows;
  if (t.observations.rows != steps + 1) {
    throw Damaged(at, "dataset 'observations' has " + std::to_string(t.observations.rows) +
                          " rows for the " + std::to_string(steps) +
                          " rows of 'actions'; expected one more (T + 1 observations, T actions)");
  }
  const auto per_step = [&](const std::string& what, int64_t n) {
    if (n != steps) {
      throw Damaged(at, "dataset '" + what + "' has " + std::to_string(n) + " entries for " +
                            std::to_string(steps) + " steps; expected one per step");
    }
  };
  per_step("rewards", t.rewards.rows);
  per_step("terminations", static_cast<int64_t>(t.terminations.size()));
  per_step("truncations", static_cast<int64_t>(t.truncations.size()));
  if (!t.acted_by.empty()) per_step("infos/acted_by", static_cast<int64_t>(t.acted_by.size()));
  if (t.teacher_action.rows > 0 && t.teacher_action.cols != act_dim) {
    throw Damaged(at, "dataset 'infos/teacher_action' is " + shape(t.teacher_action) +
                          "; the action space has " + std::to_string(act_dim) + " columns");
  }
}

Trajectory DatasetReader::Read(int i) const {
  EpisodeArrays a;
  Read(i, &a);
  Trajectory t;
  t.observations = FromArray(a.observations);
  t.actions = FromArray(a.actions);
  t.rewards = Eigen::Map<const Eigen::VectorXd>(a.rewards.values.data(), a.rewards.rows);
  t.terminations = std::move(a.terminations);
  t.truncations = std::move(a.truncations);
  t.controller_actions = FromArray(a.teacher_action);
  t.acted_by = std::move(a.acted_by);
  t.seed = a.seed;
  t.initial_state =
      Eigen::Map<const Eigen::VectorXd>(a.initial_state.data(), a.initial_state.size());
  t.success = a.success;
  return t;
}

Dataset ReadDataset(const std::string& dir) {
  const DatasetReader reader(dir);
  Dataset d = reader.header();
  d.episodes.reserve(reader.episodes());
  for (int i = 0; i < reader.episodes(); ++i) d.episodes.push_back(reader.Read(i));
  return d;
}

}  // namespace demogym
