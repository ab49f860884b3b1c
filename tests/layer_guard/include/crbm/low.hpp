#pragma once
namespace crbm {
int low_value();
}  // namespace crbm
