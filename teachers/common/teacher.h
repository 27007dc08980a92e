// Controllers (the teachers here; learned policies run as PolicyController,
// learners/policy_controller.h) and the teacher registry. A teacher sees what a
// demonstrator sees: the (noisy) observation, never the true state.
#ifndef DEMOGYM_TEACHERS_COMMON_TEACHER_H_
#define DEMOGYM_TEACHERS_COMMON_TEACHER_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/options.h"
#include "envs/common/env.h"

namespace demogym {

// Maps an observation to an action.
class Controller {
 public:
  virtual ~Controller() = default;
  // Called at the start of every episode (stateful controllers reset here).
  virtual void Reset(uint64_t episode_seed) { (void)episode_seed; }
  virtual void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                   Eigen::Ref<Eigen::VectorXd> action) = 0;
};

struct TeacherSpec {
  std::string id;
  std::string description;
  std::string source;                // seed section the controller comes from
  std::vector<std::string> env_ids;  // envs it can drive
  std::vector<OptionSpec> options;
};

// Makes a teacher for a concrete env (its parameters come from the env).
using TeacherFactory =
    std::function<std::unique_ptr<Controller>(const Env& env, const Options& options)>;

class TeacherRegistry {
 public:
  void Add(TeacherSpec spec, TeacherFactory factory);
  // NotFound for an unknown id (lists the known ones); InvalidArgument for a
  // teacher of another env (names the envs it drives) or bad options.
  std::unique_ptr<Controller> Make(const std::string& id, const Env& env,
                                   const Options& options) const;
  const TeacherSpec* Find(const std::string& id) const;
  const std::vector<TeacherSpec>& specs() const { return specs_; }
  std::vector<std::string> TeachersFor(const std::string& env_id) const;

 private:
  std::vector<TeacherSpec> specs_;
  std::vector<TeacherFactory> factories_;
};

// All built-in teachers (teachers/register_teachers.cc).
const TeacherRegistry& BuiltinTeachers();

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_TEACHER_H_
