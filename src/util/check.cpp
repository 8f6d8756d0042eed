#include "robodance/util/check.hpp"

namespace robodance::util {

void size_error(std::string_view component, std::string_view needs, std::size_t expected, std::size_t got,
                std::string_view unit) {
  throw Error(std::string(component), std::string(needs) + " " + std::to_string(expected) + " " + std::string(unit) +
                                          ", got " + std::to_string(got));
}

}  // namespace robodance::util
