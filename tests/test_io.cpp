// Model files (safetensors) and feature files (MAT, CSV): round trips and damaged inputs.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "crbm/conditional_dbn.hpp"
#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/feature_files.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "harness.hpp"
#include "shared_data.hpp"

using namespace crbm;

namespace {

SafetensorsFile sample_file() {
  SafetensorsFile f;
  f.metadata["crbm.model"] = "crbm";
  f.metadata["note"] = "quote \" and newline \n";
  f.tensors.push_back({"W", 2, 3, {1, 2, 3, 4, 5, 6}});
  f.tensors.push_back({"b", 1, 1, {-7.5f}});
  return f;
}

std::string with_header(const std::string& json, const std::string& data) {
  std::string out(8, '\0');
  const std::uint64_t n = json.size();
  std::memcpy(out.data(), &n, 8);
  return out + json + data;
}

}  // namespace

TEST_CASE("safetensors files round-trip and are readable as the format says", "[core][io]") {
  const SafetensorsFile f = sample_file();
  const std::string bytes = serialize_safetensors(f);
  std::uint64_t header_len;
  std::memcpy(&header_len, bytes.data(), 8);
  CHECK((8 + header_len) % 8 == 0);
  CHECK(bytes.substr(8, 1) == "{");
  const SafetensorsFile g = parse_safetensors(bytes, "mem");
  CHECK(g.metadata == f.metadata);
  REQUIRE(g.tensors.size() == 2);
  CHECK(g.find("W", "mem").data == f.tensors[0].data);
  CHECK(g.find("b", "mem").rows == 1);
  CHECK_THROWS_WITH(g.find("nope", "mem"), Catch::Contains("missing tensor 'nope'"));
}

TEST_CASE("damaged or foreign safetensors files give FormatError", "[core][io]") {
  const std::string good = serialize_safetensors(sample_file());
  const std::string data(28, '\0');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "shorter than"},
      {good.substr(0, 20), "header length"},
      {good.substr(0, good.size() - 4), "outside"},
      {with_header("{\"W\": {\"dtype\": \"F64\", \"shape\": [1, 1], \"data_offsets\": [0, 8]}}",
                   data),
       "dtype"},
      {with_header("{\"W\": {\"dtype\": \"F32\", \"shape\": [2, 2], \"data_offsets\": [0, 40]}}",
                   data),
       "outside"},
      {with_header("{\"W\": {\"dtype\": \"F32\", \"shape\": [2, 2], \"data_offsets\": [0, 12]}}",
                   data),
       "bytes for shape"},
      {with_header("{\"W\": {\"dtype\": \"F32\", \"shape\": [1, 2], \"data_offsets\": [0, 8]},"
                   " \"V\": {\"dtype\": \"F32\", \"shape\": [1, 2], \"data_offsets\": [4, 12]}}",
                   data),
       "overlap"},
      {with_header("[1, 2, 3]", data), "not a JSON object"},
      {with_header("{\"W\": ", data), "not JSON"},
      {with_header("{\"__metadata__\": {\"a\": 3}}", data), "not a string"},
      {with_header("{\"W\": {\"dtype\": \"F32\"}}", data), "lacks"},
      {std::string("\xff\xff\xff\xff\xff\xff\xff\x7f") + "junk", "header length"},
  };
  for (const auto& [bytes, message] : cases) {
    INFO("expecting: " << message);
    CHECK_THROWS_AS(parse_safetensors(bytes, "case"), FormatError);
    CHECK_THROWS_WITH(parse_safetensors(bytes, "case"), Catch::Contains(message));
  }
}

TEST_CASE("atomic writes leave the old file intact on failure and no temp files", "[core][io]") {
  const test::TempDir dir("io");
  const std::string path = dir / "model.safetensors";
  write_safetensors(path, sample_file());
  CHECK(read_safetensors(path).tensors.size() == 2);
  CHECK_THROWS_WITH(write_safetensors(dir / "missing/x.safetensors", sample_file()),
                    Catch::Contains("does not exist"));
  std::remove(path.c_str());
  CHECK(rmdir(dir.path().c_str()) == 0);  // empty: no temp file left behind
}

TEST_CASE("model parameters save and load, and other model types are refused", "[io][models]") {
  CRBM_BACKEND_UNDER_TEST(be);
  CrbmConfig c;
  c.visible = 5;
  c.hidden = 7;
  ConditionalRbm a(be, c);
  const SafetensorsFile file = model_to_safetensors(a);
  CHECK(file.metadata.at("crbm.model") == "crbm");
  CHECK(file.metadata.at("crbm.hyper.hidden") == "7");
  c.seed = 99;
  ConditionalRbm b(be, c);
  load_parameters(b, parse_safetensors(serialize_safetensors(file), "mem"), "mem");
  CHECK(be.download(b.parameter("W").value) == be.download(a.parameter("W").value));
  c.hidden = 8;
  ConditionalRbm wrong_shape(be, c);
  CHECK_THROWS_WITH(load_parameters(wrong_shape, file, "mem"), Catch::Contains("needs 5x8"));
  FcrbmConfig f;
  f.visible = 5;
  f.labels = 2;
  f.hidden = 7;
  FactoredConditionalRbm other(be, f);
  CHECK_THROWS_WITH(load_parameters(other, file, "mem"), Catch::Contains("not a fcrbm"));
}

TEST_CASE("CSV feature files: numbers, a header line, clear errors with line numbers",
          "[core][io]") {
  const HostSequence s = parse_csv_sequence("x,y,z\r\n1,2,3\r\n4.5, -6 ,7e-1\n\n", "f.csv");
  CHECK(s.rows == 2);
  CHECK(s.dim == 3);
  CHECK(s.frames == std::vector<float>{1, 2, 3, 4.5f, -6, 0.7f});
  CHECK_THROWS_WITH(parse_csv_sequence("1,2\n3\n", "f.csv"), Catch::Contains("f.csv:2"));
  CHECK_THROWS_WITH(parse_csv_sequence("1,2\n3,abc\n", "f.csv"), Catch::Contains("f.csv:2"));
  CHECK_THROWS_WITH(parse_csv_sequence("1,nan\n", "f.csv"), Catch::Contains("holds no rows"));
  CHECK_THROWS_AS(parse_csv_sequence("", "f.csv"), FormatError);
}

TEST_CASE("MAT v5 files written by crbm read back exactly, and damaged ones are refused",
          "[core][io]") {
  const test::TempDir tmp("mat");
  const std::string& dir = tmp.path();
  std::vector<HostSequence> seqs(2);
  seqs[0].rows = 3;
  seqs[0].dim = 2;
  seqs[0].frames = {1, 2, 3, 4, 5, 6.5f};
  seqs[1].rows = 1;
  seqs[1].dim = 2;
  seqs[1].frames = {-1, 0.25f};
  const std::string path = dir + "/f.mat";
  write_mat_sequences(path, "train_data", seqs);
  CHECK(mat_variables(path) == std::vector<std::string>{"train_data"});
  const auto back = read_mat_sequences(path, "train_data");
  REQUIRE(back.size() == 2);
  CHECK(back[0].rows == 3);
  CHECK(back[0].dim == 2);
  CHECK(back[0].frames == seqs[0].frames);
  CHECK(back[1].frames == seqs[1].frames);
  CHECK_THROWS_WITH(write_mat_sequences(dir + "/missing/f.mat", "x", seqs),
                    Catch::Contains("does not exist"));
  // Truncated at every eighth byte: a FormatError (or, where the cut leaves whole variables, a
  // result), never a crash.
  const std::string bytes = read_file_bytes(path);
  for (std::size_t cut = 0; cut < bytes.size(); cut += 8) {
    write_file_atomically(dir + "/cut.mat", bytes.substr(0, cut));
    try {
      for (const auto& name : mat_variables(dir + "/cut.mat"))
        (void)read_mat_sequences(dir + "/cut.mat", name);
    } catch (const FormatError&) {
    }
  }
  // A function handle is refused before libmatio reads it: its reader leaks the variables it has
  // read for one when a later one fails (a fuzz finding, tests/data/fuzz/). So is a class the
  // format does not define. Byte 0x90 is the class in the top-level array's flags.
  std::string odd = bytes;
  REQUIRE(odd[0x90] == 1);  // the cell array
  odd[0x90] = 16;
  write_file_atomically(dir + "/handle.mat", odd);
  CHECK_THROWS_WITH(mat_variables(dir + "/handle.mat"), Catch::Contains("function handle"));
  CHECK_THROWS_WITH(read_mat_sequences(dir + "/handle.mat", "train_data"),
                    Catch::Contains("handle.mat") && Catch::Contains("function handle"));
  odd[0x90] = 18;
  write_file_atomically(dir + "/odd.mat", odd);
  CHECK_THROWS_WITH(mat_variables(dir + "/odd.mat"), Catch::Contains("unknown class 18"));
}

TEST_CASE("MAT v5 cell arrays of frames: the MIT benchmark split", "[core][io][data]") {
  const std::string path = shared_data_dir() + "/mit-normal-walk/mit_mocap.mat";
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    WARN("CRBM_SKIP: " << path << " not found");
    return;
  }
  const auto train = read_mat_sequences(path, "train_data");
  const auto test = read_mat_sequences(path, "test_data");
  CHECK(train.size() == 35);
  CHECK(test.size() == 4);
  CHECK(train[0].rows == 100);
  CHECK(train[0].dim == 49);
  CHECK(test[3].rows == 26);
  CHECK_THROWS_WITH(read_mat_sequences(path, "nope"), Catch::Contains("train_data"));
  CHECK_THROWS_AS(read_mat_sequences(path + ".missing", "x"), FormatError);
}

TEST_CASE("model files hold everything generation needs and refuse damage", "[io][models]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const MotionDataset d = synthetic_gait_dataset(1, 80, 2);
  for (const std::string type :
       {"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm", "cdbn"}) {
    INFO(type);
    ModelBundle b;
    b.type = type;
    const std::int64_t dim = d.pipeline.dim();
    if (type == "crbm" || type == "style-crbm" || type == "gated-crbm") {
      CrbmConfig c;
      c.visible = dim;
      c.hidden = 8;
      c.labels = type == "crbm" ? 0 : static_cast<std::int64_t>(d.styles.size());
      c.gated = type == "gated-crbm";
      b.model = std::make_unique<ConditionalRbm>(be, c);
    } else if (type == "fcrbm" || type == "factored-crbm") {
      FcrbmConfig c;
      c.visible = dim;
      c.hidden = 8;
      c.order = 3;
      c.labels = type == "fcrbm" ? static_cast<std::int64_t>(d.styles.size()) : 0;
      c.style_features = 4;
      c.factors = {5, 5, 5};
      b.model = std::make_unique<FactoredConditionalRbm>(be, c);
    } else {
      b.dbn = std::make_unique<ConditionalDbn>(be, dim, std::vector<CdbnLayerSpec>{{8, 2}, {6, 2}});
    }
    b.has_pipeline = true;
    b.pipeline = d.pipeline;
    b.styles = d.styles;
    b.seeds["normal"] =
        std::vector<float>(static_cast<std::size_t>(b.history_frames() * dim), 0.5f);
    // The AR baseline fitted on the training takes travels with the model.
    const std::vector<HostSequence> seqs = d.sequences();
    b.ar_coefficients = AutoregressiveBaseline(seqs, b.history_frames()).coefficients();
    const std::string bytes = serialize_safetensors(bundle_to_safetensors(b));
    ModelBundle back = bundle_from_safetensors(be, parse_safetensors(bytes, "m"), "m");
    REQUIRE(back.ar_coefficients.size() == b.ar_coefficients.size());
    for (std::size_t i = 0; i < b.ar_coefficients.size(); i += 11) {
      CHECK(back.ar_coefficients[i] ==
            Approx(b.ar_coefficients[i]).epsilon(1e-6));  // stored as float32
    }
    CHECK(back.type == type);
    CHECK(back.styles == d.styles);
    CHECK(back.pipeline.dim() == dim);
    CHECK(back.pipeline.kept() == d.pipeline.kept());
    CHECK(back.seeds.at("normal") == b.seeds.at("normal"));
    CHECK(back.history_frames() == b.history_frames());
    const Model& m0 = *b.layers().front();
    const Model& m1 = *back.layers().front();
    CHECK(be.download(m1.parameters().front().value) == be.download(m0.parameters().front().value));
    // Damage: another format version, a missing tensor, a bad hyperparameter.
    SafetensorsFile f = parse_safetensors(bytes, "m");
    f.metadata["crbm.format"] = "99";
    CHECK_THROWS_WITH(bundle_from_safetensors(be, f, "m"), Catch::Contains("format 99"));
    f = parse_safetensors(bytes,
                          "m");  // a parameter missing ("ar." and "seed." tensors are optional)
    f.tensors.erase(std::find_if(f.tensors.begin(), f.tensors.end(), [](const TensorRecord& t) {
      return t.name.rfind("ar.", 0) != 0 && t.name.rfind("seed.", 0) != 0;
    }));
    CHECK_THROWS_AS(bundle_from_safetensors(be, f, "m"), FormatError);
    f = parse_safetensors(bytes, "m");
    f.metadata[type == "cdbn" ? "crbm.layer1.hyper.hidden" : "crbm.hyper.hidden"] = "many";
    CHECK_THROWS_WITH(bundle_from_safetensors(be, f, "m"), Catch::Contains("not a whole number"));
    f = parse_safetensors(bytes, "m");
    for (auto& t : f.tensors) {
      if (t.name == "ar.coefficients")
        t.rows -= 1, t.data.resize(t.data.size() - static_cast<std::size_t>(t.cols));
    }
    CHECK_THROWS_WITH(bundle_from_safetensors(be, f, "m"), Catch::Contains("ar.coefficients is"));
    f = parse_safetensors(bytes, "m");
    f.metadata.erase("crbm.format");
    CHECK_THROWS_WITH(bundle_from_safetensors(be, f, "m"),
                      Catch::Contains("not a crbm model file"));
    if (type == "style-crbm") {  // a type that its hyperparameters contradict
      f = parse_safetensors(bytes, "m");
      f.metadata["crbm.hyper.gated"] = "1";
      CHECK_THROWS_WITH(bundle_from_safetensors(be, f, "m"), Catch::Contains("make a gated-crbm"));
    }
  }
}

TEST_CASE("fuzzer findings stay fixed", "[core][io][fuzz]") {
  // fuzz_csv: a NUL-led first row counted as a row of zero values, and the next row then set the
  // width, so rows * dim no longer matched the values.
  CHECK_THROWS_WITH(parse_csv_sequence(std::string("\0,,1j\0 23\n3\n", 11), "f.csv"),
                    Catch::Contains("binary data"));
  const HostSequence s =
      parse_csv_sequence(",\n1,2\n", "f.csv");  // an empty first "row" is a header
  CHECK(s.rows == 1);
  CHECK(s.dim == 2);
}

TEST_CASE("an atomic write removes the temp files of killed writers and keeps those of live ones",
          "[core][io]") {
  const test::TempDir tmp("atomic");
  const std::string path = tmp.path() + "/model.crbm";
  // A pid that no longer exists: a child that has exited and been reaped.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  REQUIRE(dead > 0);
  int status = 0;
  REQUIRE(waitpid(dead, &status, 0) == dead);
  const auto touch = [](const std::string& p) { std::ofstream(p) << "partial"; };
  const std::string stale = path + ".tmp." + std::to_string(dead) + ".abcdefgh";
  const std::string live = path + ".tmp." + std::to_string(getpid()) + ".abcdefgh";
  const std::string other = tmp.path() + "/other.crbm.tmp." + std::to_string(dead) + ".abcdefgh";
  const std::string unrelated = path + ".tmp.notapid";
  for (const auto& p : {stale, live, other, unrelated}) touch(p);
  write_file_atomically(path, "new bytes");
  CHECK(read_file_bytes(path) == "new bytes");
  CHECK(!std::filesystem::exists(stale));     // a killed writer's temp file of this path
  CHECK(std::filesystem::exists(live));       // a live writer's: left alone
  CHECK(std::filesystem::exists(other));      // another path's: left alone
  CHECK(std::filesystem::exists(unrelated));  // not one of ours
  std::size_t temps = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    temps += e.path().filename().string().find(".tmp.") != std::string::npos;
  }
  CHECK(temps == 3);  // the write itself left none
}
