#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/test_util.h"
#include "train/run_log.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

// An empty directory under the build tree, removed first if present.
std::string scratch(const std::string& name) {
  std::string d = std::string(CASLAYOUT_BINARY_DIR) + "/test_train_scratch/run_log/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::string write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const char* kLog =
    R"({"split":"sample_reference","step":0,"r_out":0.25,"iou_aabb":0.01})"
    "\n"
    R"({"split":"train","step":1,"loss":0.9,"loss_eps":0.8,"loss_recon":0.1,"grad_norm":1.5,"lr":0.0005,"time_s":0.1})"
    "\n"
    R"({"split":"train","step":2,"loss":0.7,"loss_eps":0.6,"loss_recon":0.1,"grad_norm":1.2,"lr":0.0005,"time_s":0.2})"
    "\n"
    R"({"split":"val","step":2,"loss":0.75,"loss_eps":0.7,"loss_recon":0.05})"
    "\n\n"  // a blank line is fine
    R"({"split":"error","step":3,"message":"non-finite loss"})"
    "\n"
    R"({"split":"train","step":3,"loss":null,"loss_eps":0.5,"loss_recon":0.1,"grad_norm":1.0,"lr":0.0005,"time_s":0.3})"
    "\n"
    R"({"split":"sample","step":3,"r_out":0.41,"iou_aabb":0.012,"x0_err_t100":0.05,"note":"text is ignored"})"
    "\n"
    R"({"split":"future_split","step":3,"x":1})"
    "\n";

}  // namespace

TEST_CASE("a log.jsonl reads into series per split and key, in file order", "[train][run_log]") {
  const std::string path = write(scratch("basic") + "/log.jsonl", kLog);
  const RunLog log = read_run_log(path);
  CHECK(log.path == path);
  CHECK(log.lines == 8);
  CHECK(log.skipped == 2);  // the error line and the unknown split
  CHECK_FALSE(log.cut_last_line);
  CHECK(log.splits.size() == 4);
  CHECK(log.split("error") == nullptr);
  CHECK(log.split("future_split") == nullptr);

  const LogSplit* train = log.split("train");
  REQUIRE(train);
  CHECK(train->records == 3);
  const auto* loss = train->find("loss");
  REQUIRE(loss);
  REQUIRE(loss->size() == 3);
  CHECK((*loss)[0].step == 1);
  CHECK((*loss)[0].value == 0.9);
  CHECK((*loss)[1].step == 2);
  CHECK((*loss)[1].value == 0.7);
  CHECK((*loss)[2].step == 3);
  CHECK(std::isnan((*loss)[2].value));  // null: how the trainer logs a non-finite value
  REQUIRE(train->find("lr"));
  CHECK(train->find("lr")->size() == 3);
  CHECK(train->find("split") == nullptr);
  CHECK(train->find("step") == nullptr);
  CHECK(train->names.size() == 6);

  const LogSplit* val = log.split("val");
  REQUIRE(val);
  CHECK(val->records == 1);
  CHECK(val->names == std::vector<std::string>{"loss", "loss_eps", "loss_recon"});
  CHECK(val->find("loss_recon")->at(0).value == 0.05);

  const LogSplit* sample = log.split("sample");
  REQUIRE(sample);
  CHECK(sample->find("note") == nullptr);  // strings are not series
  CHECK(sample->find("x0_err_t100")->at(0).value == 0.05);
  CHECK(sample->find("r_out")->at(0).step == 3);
  const LogSplit* ref = log.split("sample_reference");
  REQUIRE(ref);
  CHECK(ref->find("r_out")->at(0).value == 0.25);
  CHECK(ref->find("x0_err_t100") == nullptr);

  CHECK(is_loss_term("loss_eps"));
  CHECK(is_loss_term("ce_wardrobe"));
  for (const char* k : {"step", "split", "grad_norm", "lr", "time_s"}) CHECK_FALSE(is_loss_term(k));
}

TEST_CASE("a cut last line is skipped; a bad line before it is an error naming file and line",
          "[train][run_log]") {
  const std::string dir = scratch("cut");
  const std::string good = R"({"split":"train","step":1,"loss":0.9})"
                           "\n"
                           R"({"split":"train","step":2,"loss":0.8})"
                           "\n";
  const RunLog cut = read_run_log(write(dir + "/a.jsonl", good + R"({"split":"train","st)"));
  CHECK(cut.cut_last_line);
  CHECK(cut.split("train")->records == 2);
  // Trailing blank lines do not make the cut line a middle one.
  CHECK(read_run_log(write(dir + "/b.jsonl", good + R"({"split":"tr)" + std::string("\n\n"))).cut_last_line);
  // CRLF line ends are fine.
  CHECK(read_run_log(write(dir + "/crlf.jsonl", "{\"split\":\"val\",\"step\":5,\"loss\":1}\r\n"))
            .split("val")
            ->records == 1);

  const std::string mid = dir + "/c.jsonl";
  write(mid, good + R"({"split":"train","st)" + "\n" + good);
  std::string e = error_of([&] { read_run_log(mid); });
  CHECK_THAT(e, Catch::Contains(mid + ":3"));
  CHECK_THAT(e, Catch::Contains("malformed JSON"));

  const std::string nostep = write(dir + "/d.jsonl", R"({"split":"train","loss":1})" "\n" + good);
  e = error_of([&] { read_run_log(nostep); });
  CHECK_THAT(e, Catch::Contains(nostep + ":1"));
  CHECK_THAT(e, Catch::Contains("step"));

  const std::string badstep = write(dir + "/e.jsonl", good + R"({"split":"val","step":"x","loss":1})" "\n");
  e = error_of([&] { read_run_log(badstep); });
  CHECK_THAT(e, Catch::Contains(badstep + ":3"));
  CHECK_THAT(e, Catch::Contains("/step"));

  const std::string array = write(dir + "/f.jsonl", "[1, 2]\n" + good);
  CHECK_THAT(error_of([&] { read_run_log(array); }), Catch::Contains(array + ":1"));

  const std::string empty = write(dir + "/g.jsonl", "");
  const RunLog none = read_run_log(empty);
  CHECK(none.lines == 0);
  CHECK(none.splits.empty());
}

TEST_CASE("a missing log file is an error naming the path", "[train][run_log]") {
  const std::string dir = scratch("missing");
  const std::string e = error_of([&] { read_run_log(dir + "/log.jsonl"); });
  CHECK_THAT(e, Catch::Contains(dir + "/log.jsonl"));
  CHECK_THAT(e, Catch::Contains("no such log file"));
  CHECK_THAT(error_of([&] { read_run_log(dir); }), Catch::Contains("no such log file"));
}

TEST_CASE("stage folders of a run are found in training order", "[train][run_log]") {
  const std::string run = scratch("stages");
  for (const char* s : {"box", "type", "cotrain", "zeta", "property"}) write(run + "/" + s + "/log.jsonl", kLog);
  std::filesystem::create_directories(run + "/relation_latent");  // no log yet: not a stage
  write(run + "/notes.txt", "x");
  const auto stages = find_stage_logs(run);
  std::vector<std::string> names;
  for (const auto& s : stages) names.push_back(s.stage);
  CHECK(names == std::vector<std::string>{"type", "property", "cotrain", "box", "zeta"});
  CHECK(stages[0].dir == run + "/type");

  // A stage folder itself: one stage named after the folder.
  const auto one = find_stage_logs(run + "/box");
  REQUIRE(one.size() == 1);
  CHECK(one[0].stage == "box");
  CHECK(one[0].dir == run + "/box");
  CHECK(find_stage_logs(run + "/box/").at(0).stage == "box");

  // Neither: the error names the folder and says no log.jsonl was found.
  const std::string bare = scratch("bare");
  std::string e = error_of([&] { find_stage_logs(bare); });
  CHECK_THAT(e, Catch::Contains(bare));
  CHECK_THAT(e, Catch::Contains("no log.jsonl"));
  e = error_of([&] { find_stage_logs(bare + "/nope"); });
  CHECK_THAT(e, Catch::Contains("no such folder"));
  e = error_of([&] { find_stage_logs(run + "/notes.txt"); });
  CHECK_THAT(e, Catch::Contains("not a folder"));
}
