// A first look at the tensor backend: pick the backend from the environment (CRBM_BACKEND),
// put data on the device, run a matrix product and a fused sampling step, read the result back.
//
//   CRBM_BACKEND=opencl ./build/bin/example_backend_tour
#include <cstdio>
#include <vector>

#include "crbm/error.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/registry.hpp"

int main() {
  try {
    auto backend = crbm::create_backend_from_env();  // cpu unless CRBM_BACKEND says otherwise
    crbm::Backend& be = *backend;
    std::printf("backend %s on %s\n", be.name().c_str(), be.device().name.c_str());

    // A batch of 4 visible vectors (4 x 3) and weights (3 x 2): hidden input = v W.
    const std::vector<float> v = {1, 0, 1, 0, 1, 1, 1, 1, 0, 0, 0, 1};
    const std::vector<float> w = {0.5f, -1.0f, 0.25f, 2.0f, -0.5f, 0.0f};
    const std::vector<float> b = {0.1f, -0.1f};
    crbm::Tensor vis = be.alloc(4, 3), weights = be.alloc(3, 2), bias = be.alloc(1, 2);
    be.upload(vis, v.data(), v.size());
    be.upload(weights, w.data(), w.size());
    be.upload(bias, b.data(), b.size());

    crbm::Tensor input = be.alloc(4, 2), prob = be.alloc(4, 2), sample = be.alloc(4, 2);
    be.gemm(crbm::Transpose::kNo, crbm::Transpose::kNo, 1.0f, vis, weights, 0.0f, input);
    crbm::Rng rng(/*seed=*/42);
    be.bias_sigmoid_bernoulli(input, bias, prob, sample, rng.next(sample.size()));

    const auto p = be.download(prob);  // the only wait for the device
    const auto s = be.download(sample);
    for (int i = 0; i < 4; ++i) {
      std::printf("row %d: p(h=1) = %.3f %.3f  sample = %.0f %.0f\n", i, p[2 * i], p[2 * i + 1],
                  s[2 * i], s[2 * i + 1]);
    }
    const auto& c = crbm::counters(be);
    std::printf(
        "uploads %llu, downloads %llu, waits %llu, kernel launches %llu\n",
        static_cast<unsigned long long>(c.uploads), static_cast<unsigned long long>(c.downloads),
        static_cast<unsigned long long>(c.waits), static_cast<unsigned long long>(c.launches));
    return 0;
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
