// Behavioural cloning as seed 001 does it (chapter 5): the demonstrations'
// observations (selected components) -> the applied actuator values, one MLP
// trained by Levenberg-Marquardt. Inputs and targets are mapminmax-scaled
// as MATLAB's newff does; the net starts from a seeded Nguyen-Widrow draw,
// and with restarts > 1 the best of several such starts is kept.
#ifndef DEMOGYM_LEARNERS_BEHAVIOURAL_CLONING_H_
#define DEMOGYM_LEARNERS_BEHAVIOURAL_CLONING_H_

#include <functional>
#include <string>
#include <vector>

#include "learners/dataset.h"
#include "learners/levenberg_marquardt.h"
#include "learners/policy_file.h"

namespace demogym {

struct BcOptions {
  std::vector<int> hidden = {5};    // hidden layer sizes (tansig); output purelin
  std::vector<std::string> inputs;  // observation features; empty = all components
  // what the net imitates: "applied" (the recorded actuator values, teacher
  // output + disturbance, as seed 001) or "teacher" (the teacher's own output)
  std::string target = "applied";
  int epochs = 500;
  double goal = 0.0;  // training MSE in the action's units (seed 001: the noise power)
  uint64_t seed = 0;  // initial weights of restart r: Nguyen-Widrow with seed + r
  // Trainings from different initial weights; the lowest training MSE wins
  // (LM ends in different local minima from different starts, as MATLAB
  // users who retrain a net know).
  int restarts = 1;
  // Where a fresh start begins: "nguyen-widrow" (MATLAB's initnw, seed + r) or
  // "linear" (that draw, then the least-squares linear map of the data in its
  // first n_out hidden units: learners/linear_start.h; one hidden layer only).
  std::string net_init = "nguyen-widrow";
  // Warm start (DAgger's retraining): restart 0 starts
  // from this net's weights AND its input/output scalings (kept, not refit,
  // so the weights keep their meaning); restarts 1.. from Nguyen-Widrow
  // draws seed + r with scalings fit to the data. Its layer sizes must be the
  // ones `inputs`, `hidden` and the action give (InvalidArgument otherwise).
  const Mlp* warm_start = nullptr;
  double validation_fraction = 0.0;
  double weight_decay = 0.0;
  // per epoch: (epoch, mse, val_mse, mu, grad_norm)
  std::function<void(int, double, double, double, double)> on_epoch;
};

struct BcResult {
  Policy policy;
  LmResult training;         // of the kept restart
  double train_seconds = 0;  // all restarts
  int samples = 0;
  int best_restart = 0;
  std::vector<double> restart_mse;  // final training MSE of each restart
};

// Throws InvalidArgument for an empty dataset, an unknown input name, a
// hidden size of 0 or an unknown net_init (the message names it).
BcResult TrainBehaviouralCloning(const Dataset& dataset, const BcOptions& options);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_BEHAVIOURAL_CLONING_H_
