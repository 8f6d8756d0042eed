/// \file qtable.hpp
/// The Q table of the paper's learning (section 5.4): Q(s, a) for every pose
/// s (state) and every other pose a (action: "go to pose a"), 21 x 21 for
/// Baxter, all initialised to +10 ("being optimistic").
///
/// Files. JSON (the full record, for `robodance dance --q`):
///     {"format": "robodance-qtable", "version": 1,
///      "poses": ["home", ...], "fingerprint": "<PoseSet::fingerprint()>",
///      "initial_value": 10, "params": {"alpha": 0.5, ...},
///      "values": [[...], ...],             (values[s][a], n rows of n numbers)
///      "visits": [[...], ...], "reward_sums": [[...], ...]}   (optional: what learning saw)
/// CSV (for a spreadsheet): a header row "state,<pose names>", then one row
/// per state "<pose name>,<n values>". A CSV carries no fingerprint: it is
/// matched to a pose set by its names.
/// Writes go through a temp file and a rename. Loading checks everything and
/// throws robodance::Error("PATH: problem") on one line: not JSON, a wrong
/// size, a value that is not a finite number, names that repeat, a table
/// made for another pose set.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "robodance/robot/poses.hpp"

namespace robodance::learn {

/// The paper's optimistic initial value.
inline constexpr double kInitialQ = 10.0;

class QTable {
 public:
  QTable() = default;
  /// An n x n table for the poses named `pose_names` (fingerprint: of their pose set).
  QTable(std::vector<std::string> pose_names, std::string fingerprint, double initial = kInitialQ);
  /// A fresh table for `poses`.
  static QTable for_poses(const robot::PoseSet& poses, double initial = kInitialQ);

  int size() const { return n_; }
  double value(int s, int a) const { return q_[index(s, a)]; }
  void set(int s, int a, double v) { q_[index(s, a)] = v; }
  /// The action with the highest Q in state s among the other poses (a != s);
  /// ties go to the lowest index. -1 when the table has fewer than 2 poses.
  int best_action(int s) const;
  /// max over a != s of Q(s, a): the paper's max_a' Q(s', a').
  double max_value(int s) const;

  const std::vector<std::string>& pose_names() const { return names_; }
  const std::string& fingerprint() const { return fingerprint_; }
  double initial_value() const { return initial_; }
  /// Row-major values, values()[s * size() + a].
  const std::vector<double>& values() const { return q_; }
  /// What learning saw of each pair (beyond the paper, for the dance's
  /// "varied" policy and for reports): record() counts a move's reward.
  void record(int s, int a, double reward);
  /// Sets what was seen of (s, a) at once (for loaders).
  void set_observations(int s, int a, int visits, double reward_sum);
  int visits(int s, int a) const { return visits_[index(s, a)]; }
  double reward_sum(int s, int a) const { return reward_sum_[index(s, a)]; }
  /// Mean reward seen for (s, a); 0 when never tried.
  double mean_reward(int s, int a) const;
  /// True when the table carries observations (a CSV table does not).
  bool has_observations() const;

  /// What the table was learned with (alpha, gamma, bpm, ...), stored with it.
  std::map<std::string, double>& params() { return params_; }
  const std::map<std::string, double>& params() const { return params_; }

  /// Throws Error(`what`: "made for another pose set ...") unless the table was
  /// made for `poses` (same fingerprint, or for a CSV table, the same names).
  void check_matches(const robot::PoseSet& poses, const std::string& what) const;

 private:
  std::size_t index(int s, int a) const;

  int n_ = 0;
  std::vector<std::string> names_;
  std::string fingerprint_;
  double initial_ = kInitialQ;
  std::vector<double> q_;
  std::vector<int> visits_;
  std::vector<double> reward_sum_;
  std::map<std::string, double> params_;
};

void save_json(const QTable& table, const std::string& path);
QTable load_json(const std::string& path);
void save_csv(const QTable& table, const std::string& path);
QTable load_csv(const std::string& path);
/// load_json() / load_csv() of a file's text already in memory; `name` stands
/// for the file in errors.
QTable parse_json(const std::string& text, const std::string& name);
QTable parse_csv(const std::string& text, const std::string& name);
/// By extension: ".csv" is CSV, anything else JSON.
void save_qtable(const QTable& table, const std::string& path);
/// Loads (by extension) and checks that the table was made for `poses`.
QTable load_qtable(const std::string& path, const robot::PoseSet& poses);

}  // namespace robodance::learn
