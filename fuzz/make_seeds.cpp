// Writes the seed corpora of the fuzz targets, all made by crbm itself: BVH files of the built-in
// gaits, a model file of each type, CSV feature matrices, a labels.csv and MAT files.
//   make_seeds OUT   (creates OUT/fuzz_bvh, OUT/fuzz_model, OUT/fuzz_csv, OUT/fuzz_labels,
//   OUT/fuzz_mat)
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "crbm/conditional_dbn.hpp"
#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/feature_files.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/registry.hpp"

using namespace crbm;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " OUT\n";
    return 1;
  }
  try {
    const fs::path out = argv[1];
    for (const char* t : {"fuzz_bvh", "fuzz_model", "fuzz_csv", "fuzz_labels", "fuzz_mat"})
      fs::create_directories(out / t);
    const MotionDataset d = synthetic_gait_dataset(1, 12, 3);
    for (std::size_t i = 0; i < 2; ++i)
      write_bvh((out / "fuzz_bvh" / ("take" + std::to_string(i) + ".bvh")).string(),
                d.takes[i].motion, 4);

    auto be = create_backend("cpu");
    const std::int64_t dim = d.pipeline.dim();
    for (const std::string type : {"crbm", "fcrbm", "cdbn"}) {
      ModelBundle b;
      b.type = type;
      if (type == "crbm") {
        CrbmConfig c;
        c.visible = dim;
        c.hidden = 3;
        c.order = 2;
        b.model = std::make_unique<ConditionalRbm>(*be, c);
      } else if (type == "fcrbm") {
        FcrbmConfig c;
        c.visible = dim;
        c.hidden = 3;
        c.order = 2;
        c.labels = static_cast<std::int64_t>(d.styles.size());
        c.style_features = 2;
        c.factors = {2, 2, 2};
        b.model = std::make_unique<FactoredConditionalRbm>(*be, c);
      } else {
        b.dbn =
            std::make_unique<ConditionalDbn>(*be, dim, std::vector<CdbnLayerSpec>{{3, 2}, {2, 1}});
      }
      b.has_pipeline = true;
      b.pipeline = d.pipeline;
      b.styles = d.styles;
      b.seeds[d.styles[0]] =
          std::vector<float>(static_cast<std::size_t>(b.history_frames() * dim), 0.5f);
      save_model_file((out / "fuzz_model" / (type + ".crbm")).string(), b);
    }

    const auto seqs = d.sequences();
    std::ofstream(out / "fuzz_csv" / "features.csv") << "a,b,c\n1,2,3\n-4.5,6e-1,7\n";
    std::ofstream(out / "fuzz_labels" / "labels.csv")
        << "file,style\nwalk_001.bvh,normal\n\"a,b.bvh\",tired\n";
    write_mat_sequences((out / "fuzz_mat" / "cells.mat").string(), "train_data",
                        {seqs[0], seqs[1]});
    std::cout << "seed corpora in " << out.string() << "\n";
    return 0;
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
