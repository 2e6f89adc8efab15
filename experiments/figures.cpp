#include "figures.hpp"

namespace smctune::cli {

std::string make_compare_figures(const std::string&, const std::vector<std::string>&) {
  return "figures: not yet implemented";
}

}  // namespace smctune::cli
