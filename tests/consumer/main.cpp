// Uses crbm through its umbrella header alone: the backend the environment selects, a product,
// and a model made by the factory.
#include <crbm/crbm.hpp>
#include <cstdio>
#include <vector>

int main() {
  try {
    auto be = crbm::create_backend_from_env();
    crbm::Tensor a = be->alloc(2, 2), c = be->alloc(2, 2);
    const std::vector<float> v = {1, 2, 3, 4};
    be->upload(a, v.data(), v.size());
    be->gemm(crbm::Transpose::kNo, crbm::Transpose::kNo, 1.0f, a, a, 0.0f, c);
    const auto out = be->download(c);
    std::printf("crbm %s on %s: %g %g %g %g\n", CRBM_VERSION_STRING, be->name().c_str(), out[0],
                out[1], out[2], out[3]);
    crbm::ModelStack model = crbm::make_model(*be, "crbm", {{"visible", "3"}, {"hidden", "4"}});
    if (model.frame_dim() != 3) return 1;
    return out == std::vector<float>{7, 10, 15, 22} ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
