// expect: sigma_point_scheme
// errors with GNU: 2 (g++ also refuses the declaration of a filter whose type it could not form)
//
// A second template argument that is not a sigma-point scheme: the constraint names the concept.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct not_a_scheme {};

int main() {
  kf::ukf<cv, not_a_scheme> filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter;
}
