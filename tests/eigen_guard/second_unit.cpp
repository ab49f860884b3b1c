#include <Eigen/Dense>

float second_unit_norm(int n) { return Eigen::VectorXf::Ones(n).norm(); }
