// The identification experiments of issue 8 (seeds 000, 002, 003), run as
// `demogym experiment NAME`: collect identification data from an env with an
// excitation teacher, fit the seed's models (learners/sysid), validate them
// on the held-out part, and put our numbers beside the seed's.
//   sysid-furuta-nnarmax  seed 000: FurutaSwingUp-v0, furuta-energy-lqr
//                         mode = mixed (MLPrS, swing-up + catch, sinusoidal
//                         tracking) at 50 Hz; two MISO NNARMAX networks for
//                         alpha and beta (na = nb = 4, nc = 1, 4 tansig
//                         units, LM, weight decay 1e-3, skip 10) beside an
//                         NNARX of the same size; 1-step, k-step errors and
//                         the correlation tests.
//   sysid-muscle          seed 003: MuscleArmReach-v0, muscle-mlprs, 1,000
//                         samples at 0.1 s split 500/500; static (series-
//                         parallel) and dynamic (recurrent) LNU, QNU and MLP;
//                         SSE and R^2 of training and testing (Tables 2, 3).
//   sysid-mlp-vs-elman    seed 002: NNARX MLP [2 2 1] with delay 8 against an
//                         Elman network, 900 muscle samples split 675/225;
//                         MSE and the correlation verdicts (Table 1).
// Data, split and model choices: docs/decisions.md "Identification (issue 8)".
#ifndef DEMOGYM_EXPERIMENTS_SYSID_EXPERIMENTS_H_
#define DEMOGYM_EXPERIMENTS_SYSID_EXPERIMENTS_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"

namespace demogym {

struct SysidExperimentSpec {
  std::string name;
  std::string source;   // "seed 000", ...
  std::string summary;  // one line for `demogym experiment --list`
};

const std::vector<SysidExperimentSpec>& SysidExperiments();
// nullptr for a name that is not an identification experiment.
const SysidExperimentSpec* FindSysidExperiment(const std::string& name);

struct SysidExperimentOverrides {
  bool quick = false;  // the tests' short version: shorter data, fewer epochs
  int epochs = 0;      // > 0: every model's epochs
  uint64_t seed = 0;   // data episodes seeded seed + k (+ the experiment's offset); weights
  bool progress = true;
};

// Runs the experiment against `client`'s server and writes DIR/dataset,
// DIR/<model>.json (one model file per model), DIR/predictions.json (the
// measured and predicted series for the pictures) and DIR/results.json.
// Returns the results document ("kind": "sysid"); its "rows" are the table
// rows {experiment, model, quantity, seed, ours}.
nlohmann::json RunSysidExperiment(Client* client, const SysidExperimentSpec& spec,
                                  const SysidExperimentOverrides& overrides,
                                  const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_SYSID_EXPERIMENTS_H_
