#include "robodance/util/warning.hpp"

#include <iostream>
#include <memory>
#include <mutex>
#include <utility>

namespace robodance::util {
namespace {

struct Registry {
  std::mutex m;
  std::shared_ptr<const WarningSink> sink;  // null: the default
};

Registry& registry() {
  static Registry r;
  return r;
}

void to_stderr(std::string_view message) { std::cerr << "robodance: " << message << "\n"; }

}  // namespace

WarningSink set_warning_sink(WarningSink sink) {
  auto next = sink ? std::make_shared<const WarningSink>(std::move(sink)) : nullptr;
  Registry& r = registry();
  std::shared_ptr<const WarningSink> old;
  {
    std::lock_guard lock(r.m);
    old = std::exchange(r.sink, std::move(next));
  }
  return old ? *old : WarningSink{};
}

void warn(std::string_view message) {
  Registry& r = registry();
  std::shared_ptr<const WarningSink> sink;
  {
    std::lock_guard lock(r.m);
    sink = r.sink;
  }
  if (sink)
    (*sink)(message);
  else
    to_stderr(message);
}

}  // namespace robodance::util
