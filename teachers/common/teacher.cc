#include "teachers/common/teacher.h"

#include "core/status.h"

namespace demogym {

void TeacherRegistry::Add(TeacherSpec spec, TeacherFactory factory) {
  if (Find(spec.id) != nullptr) throw Internal("teacher '" + spec.id + "' registered twice");
  specs_.push_back(std::move(spec));
  factories_.push_back(std::move(factory));
}

const TeacherSpec* TeacherRegistry::Find(const std::string& id) const {
  for (const TeacherSpec& s : specs_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

std::vector<std::string> TeacherRegistry::TeachersFor(const std::string& env_id) const {
  std::vector<std::string> ids;
  for (const TeacherSpec& s : specs_) {
    for (const std::string& e : s.env_ids) {
      if (e == env_id) ids.push_back(s.id);
    }
  }
  return ids;
}

std::unique_ptr<Controller> TeacherRegistry::Make(const std::string& id, const Env& env,
                                                  const Options& options) const {
  for (size_t i = 0; i < specs_.size(); ++i) {
    if (specs_[i].id != id) continue;
    bool drives = false;
    std::string envs;
    for (const std::string& e : specs_[i].env_ids) {
      drives = drives || e == env.spec().id;
      envs += (envs.empty() ? "" : ", ") + e;
    }
    if (!drives) {
      std::string fitting;
      for (const std::string& t : TeachersFor(env.spec().id)) {
        fitting += (fitting.empty() ? "" : ", ") + t;
      }
      throw InvalidArgument("teacher '" + id + "' drives " + envs + ", not " + env.spec().id +
                            "; teachers for " + env.spec().id + ": " +
                            (fitting.empty() ? "none" : fitting));
    }
    return factories_[i](env, options);
  }
  std::string known;
  for (const TeacherSpec& s : specs_) known += (known.empty() ? "" : ", ") + s.id;
  throw NotFound("unknown teacher '" + id + "'; known teachers: " + known +
                 " (demogym envs lists them per env)");
}

}  // namespace demogym
