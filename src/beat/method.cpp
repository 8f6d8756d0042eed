#include "robodance/beat/beats.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

Method parse_method(const std::string& name) {
  if (name == "paper") return Method::paper;
  if (name == "multifeature") return Method::multifeature;
  if (name == "learned") return Method::learned;
  if (name == "committee") return Method::committee;
  if (name == "default") return default_method;
  std::string known;
  for (const std::string& n : method_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error("--method", "unknown beat method '" + name + "' (" + known + ")");
}

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names{"paper", "multifeature", "learned", "committee", "default"};
  return names;
}

const char* to_string(Method m) {
  switch (m) {
    case Method::paper: return "paper";
    case Method::multifeature: return "multifeature";
    case Method::learned: return "learned";
    case Method::committee: return "committee";
  }
  return "?";
}

}  // namespace robodance::beat
