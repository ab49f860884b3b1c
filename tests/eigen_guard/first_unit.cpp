#include <Eigen/Dense>

float first_unit_sum(int n) { return Eigen::VectorXf::Ones(n).sum(); }
