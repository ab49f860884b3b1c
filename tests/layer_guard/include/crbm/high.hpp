#pragma once
namespace crbm {
int high_value();
}  // namespace crbm
