#include "robodance/robot/model.hpp"

#include <cmath>
#include <sstream>

#include "robodance/error.hpp"

namespace robodance::robot {

std::vector<std::string> Model::joint_names() const {
  std::vector<std::string> names;
  names.reserve(nq());
  for (const auto& arm : arms)
    for (const auto& j : arm.joints) names.push_back(j.name);
  return names;
}

void Model::check_within_limits(const JointVector& q, const std::string& what, double slack) const {
  if (q.size() != nq()) {
    std::ostringstream m;
    m << "expected " << nq() << " joint angles, got " << q.size();
    throw Error(what, m.str());
  }
  for (int i = 0; i < nq(); ++i) {
    const JointLimits& l = limits(i);
    if (std::isfinite(q[i]) && q[i] >= l.lower - slack && q[i] <= l.upper + slack) continue;
    // Only a violation pays for the message (this runs for every move command).
    std::ostringstream m;
    if (!std::isfinite(q[i]))
      m << "joint " << joint(i).name << " is not a finite number";
    else if (q[i] < l.lower - slack)
      m << "joint " << joint(i).name << " = " << q[i] << " is below its limit " << l.lower;
    else
      m << "joint " << joint(i).name << " = " << q[i] << " is above its limit " << l.upper;
    throw Error(what, m.str());
  }
}

}  // namespace robodance::robot
