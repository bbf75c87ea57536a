// Standalone replay driver for fuzz_scene.cpp, for builds without libFuzzer (GCC, or clang without
// -fsanitize=fuzzer): runs every file of the seed corpus, then N deterministic mutations of it
// (seeded PRNG: bit flips, JSON tokens and field names inserted, deletions, splices of two seeds,
// duplicated chunks and fields, number swaps, and structural edits of the parsed JSON tree) through
// the target. Mutant K depends only on the corpus, the seed and K, never on the verdicts, so a
// finding is reproduced by its seed and index.
//
//   fuzz_scene [--corpus DIR]... [FILE]... [--runs N] [--seed S] [--max-len BYTES] [--slow-ms MS]
//              [--trace] [--only K --write FILE]
//
// Exit status 0 when every input was handled; a finding aborts in the target (its message and the
// input are on stderr). --trace prints "run K" before each input (to find the K of a sanitizer
// report); --only K --write FILE writes mutant K to FILE without running anything.
#include <google/protobuf/descriptor.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "qdstar/v1/scene.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace qdstar::fuzz {

enum class Verdict { kRefusedByParser = 0, kRefusedByValidation = 1, kAccepted = 2 };
/// The body of LLVMFuzzerTestOneInput (fuzz_scene.cpp), returning how far the input got.
Verdict check_scene_input(std::string_view input);

namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;
using nlohmann::json;

struct Options {
  std::vector<fs::path> corpus;  ///< directories (their *.json) and files
  long runs = 20000;
  std::uint64_t seed = 1;
  std::size_t max_len = 64 * 1024;
  double slow_ms = 5000;
  bool trace = false;
  long only = -1;
  fs::path write;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr, "fuzz_scene: %s\nusage: fuzz_scene [--corpus DIR]... [FILE]... [--runs N] [--seed S] "
                       "[--max-len BYTES] [--slow-ms MS] [--trace] [--only K --write FILE]\n", why);
  std::exit(2);
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    try {
      if (a == "--corpus") o.corpus.emplace_back(value());
      else if (a == "--runs") o.runs = std::stol(value());
      else if (a == "--seed") o.seed = std::stoull(value());
      else if (a == "--max-len") o.max_len = std::stoul(value());
      else if (a == "--slow-ms") o.slow_ms = std::stod(value());
      else if (a == "--trace") o.trace = true;
      else if (a == "--only") o.only = std::stol(value());
      else if (a == "--write") o.write = value();
      else if (!a.empty() && a[0] == '-') usage(("unknown option " + a).c_str());
      else o.corpus.emplace_back(a);
    } catch (const std::logic_error&) {
      usage(("bad number for " + a).c_str());
    }
  }
  if (o.runs < 0) usage("--runs must be >= 0");
  if (o.only >= 0 && o.write.empty()) usage("--only needs --write FILE");
  return o;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> load_corpus(const std::vector<fs::path>& paths) {
  std::vector<fs::path> files;
  for (const auto& p : paths) {
    if (fs::is_directory(p)) {
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      usage(("no such corpus file or directory: " + p.string()).c_str());
    }
  }
  std::sort(files.begin(), files.end());  // directory order is not deterministic
  std::vector<std::string> out;
  for (const auto& f : files) out.push_back(read_file(f));
  return out;
}

/// Field names, enum value names and materials of the scene schema, quoted, for insertion.
std::vector<std::string> schema_words() {
  std::set<std::string> words;
  std::vector<const pb::Descriptor*> todo{v1::Scene::descriptor()};
  std::set<const pb::Descriptor*> seen;
  while (!todo.empty()) {
    const pb::Descriptor* d = todo.back();
    todo.pop_back();
    if (!seen.insert(d).second) continue;
    for (int i = 0; i < d->field_count(); ++i) {
      const auto* f = d->field(i);
      words.insert(f->name());
      words.insert(f->json_name());
      if (f->message_type()) todo.push_back(f->message_type());
      if (f->enum_type())
        for (int k = 0; k < f->enum_type()->value_count(); ++k) words.insert(f->enum_type()->value(k)->name());
    }
  }
  for (const char* m : {"basalt", "granite", "iron", "ice", "ideal_gas", "Basalt", "water"}) words.insert(m);
  std::vector<std::string> out;
  for (const auto& w : words) out.push_back("\"" + w + "\"");
  return out;
}

/// JSON fragments that stress the parser and the range checks.
const std::vector<std::string>& tokens() {
  static const std::vector<std::string> t = {
      "{", "}", "[", "]", "\"", ",", ":", "-", ".", "e", "E", "+", "0", "1", "null", "true", "false", "{}", "[]",
      "1e999", "-1e999", "1e-400", "NaN", "\"NaN\"", "\"Infinity\"", "\"-Infinity\"", "\"nan\"", "\"1e999\"", "-0",
      "2147483647", "2147483648", "-2147483649", "4294967296", "9223372036854775807", "9223372036854775808",
      "18446744073709551616", "1e30", "-1e30", "5e-324", "0.1", "89.999", "90", "1e5", "100001", "7", "9", "-1",
      "\"\\u0000\"", "\"\\ud800\"", "\"\\uDFFF\\uD800\"", "\"\xff\xfe\"", "\"\xc0\x80\"", "\\", "\"\\\"", "/*", "//",
      "\"12\"", "\" 12\"", "\"0x10\"", "\"1.5\"", "\t", "\n", "\xef\xbb\xbf"};
  return t;
}

/// Values of the structural mutator by field type: boundaries of the range checks, overflows,
/// the proto3 JSON spellings of NaN and infinities, quoted numbers, and wrong types.
struct Values {
  std::vector<json> doubles = {json(0), json(-0.0), json(-1), json(1), json(0.5), json(0.999), json(1.0000001),
                               json(1e-3), json(1e-300), json(5e-324), json(2), json(10), json(89), json(89.0001),
                               json(90), json(1e5), json(100000.1), json(1e6), json(1e7), json(1.0001e7), json(1e12),
                               json(1e15), json(1e30), json(-1e30), json(1.7976931348623157e308), json("NaN"),
                               json("Infinity"), json("-Infinity"), json("1e3"), json("0x10"), json(" 1"), json(""),
                               json(2147483648LL), json(std::numeric_limits<std::uint64_t>::max())};
  std::vector<json> ints = {json(0), json(-1), json(1), json(2), json(3), json(7), json(8), json(15), json(16), json(19),
                            json(20), json(40), json(41), json(100), json(1000), json(1001), json(4000), json(4001),
                            json(10000), json(10001), json(2000000), json(2000001), json(20000000), json(20000001),
                            json(2147483647), json(-2147483648LL), json(2147483648LL), json(3000000000LL),
                            json(-9223372036854775807LL), json(std::numeric_limits<std::uint64_t>::max()), json(1.0),
                            json(1.5), json(1e10), json("12"), json("-3"), json("1e2"), json("NaN"), json(" 7")};
  std::vector<json> strings = {json(""), json("basalt"), json("granite"), json("iron"), json("ice"), json("Basalt"),
                               json("ideal_gas"), json("water"), json(std::string(300, 'x')), json("\xc3\xa9"),
                               json(std::string("a\0b", 3)), json(" basalt"), json("NaN")};
  std::vector<json> odd = {json(nullptr), json(true), json(false), json::object(), json::array(), json::array({1, 2}),
                           json("NaN"), json(-1), json(1e30)};
};

/// The message type of each object of a parsed scene, and the field of each value.
struct Node {
  json* value;
  const pb::Descriptor* message;     ///< the object's message type (objects only; null: unknown)
  const pb::FieldDescriptor* field;  ///< the field this value is for (null: the root or unknown)
};

const pb::FieldDescriptor* field_of(const pb::Descriptor* d, const std::string& key) {
  if (d == nullptr) return nullptr;
  for (int i = 0; i < d->field_count(); ++i)
    if (d->field(i)->name() == key || d->field(i)->json_name() == key) return d->field(i);
  return nullptr;
}

void collect(json& j, const pb::Descriptor* d, const pb::FieldDescriptor* f, std::vector<Node>& out) {
  out.push_back({&j, j.is_object() ? d : nullptr, f});
  if (j.is_object()) {
    for (auto& item : j.items()) {
      const pb::FieldDescriptor* cf = field_of(d, item.key());
      const pb::Descriptor* cd = cf != nullptr && !cf->is_map() ? cf->message_type() : nullptr;
      collect(item.value(), cd, cf, out);
    }
  } else if (j.is_array()) {
    for (auto& e : j) collect(e, d, f, out);
  }
}

class Mutator {
 public:
  Mutator(std::vector<std::string> seeds, std::uint64_t seed, std::size_t max_len)
      : seeds_(std::move(seeds)), rng_(seed), max_len_(max_len), words_(schema_words()) {}

  /// The next mutant: one to three edits of a seed or of the previous mutant (when that is still
  /// JSON). Half of the edits work on the parsed tree, half on the bytes.
  std::string next() {
    const bool chain = !prev_.empty() && below(2) == 0 && json::accept(prev_);
    std::string s = chain ? prev_ : seeds_[below(seeds_.size())];
    const std::size_t edits = 1 + below(3);
    for (std::size_t i = 0; i < edits; ++i) {
      if (below(2) == 0) structural(s);
      else edit(s);
    }
    if (s.size() > max_len_) s.resize(max_len_);
    prev_ = s;
    return s;
  }

 private:
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng_() % n); }
  std::size_t pos(const std::string& s) { return below(s.size() + 1); }
  template <typename T>
  const T& pick(const std::vector<T>& v) { return v[below(v.size())]; }

  /// A value for field `f` (null: any): usually of the right JSON type, sometimes not.
  json value_for(const pb::FieldDescriptor* f, int depth = 0) {
    using F = pb::FieldDescriptor;
    if (f == nullptr || below(8) == 0) return pick(values_.odd);
    switch (f->cpp_type()) {
      case F::CPPTYPE_DOUBLE:
      case F::CPPTYPE_FLOAT: return pick(values_.doubles);
      case F::CPPTYPE_INT32:
      case F::CPPTYPE_INT64:
      case F::CPPTYPE_UINT32:
      case F::CPPTYPE_UINT64: return pick(values_.ints);
      case F::CPPTYPE_BOOL: return json(below(2) == 0);
      case F::CPPTYPE_STRING: return pick(values_.strings);
      case F::CPPTYPE_ENUM: {
        const auto* e = f->enum_type();
        switch (below(4)) {
          case 0: return json(static_cast<int>(below(12)) - 1);  // numbers, known and not
          case 1: {
            std::string n = e->value(static_cast<int>(below(static_cast<std::size_t>(e->value_count()))))->name();
            for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            return json(n);
          }
          default: return json(e->value(static_cast<int>(below(static_cast<std::size_t>(e->value_count()))))->name());
        }
      }
      case F::CPPTYPE_MESSAGE: {
        json o = json::object();
        const auto* d = f->message_type();
        if (f->is_map()) {
          o[below(2) ? "k" : ""] = pick(values_.strings);
          return o;
        }
        if (depth < 3 && d->field_count() > 0 && d->file()->package() != "google.protobuf")
          for (std::size_t i = below(3); i > 0; --i) {
            const auto* cf = d->field(static_cast<int>(below(static_cast<std::size_t>(d->field_count()))));
            o[cf->name()] = value_for(cf, depth + 1);
          }
        return o;
      }
    }
    return json(nullptr);
  }

  /// Parse the text as JSON and change one node of the tree, knowing its field where the schema
  /// does (else insert a token).
  void structural(std::string& s) {
    json j = json::parse(s, nullptr, false);
    if (j.is_discarded()) {
      s.insert(pos(s), pick(tokens()));
      return;
    }
    std::vector<Node> nodes;
    collect(j, v1::Scene::descriptor(), nullptr, nodes);
    const Node n = nodes[below(nodes.size())];
    switch (below(8)) {
      case 0:
      case 1:
      case 2:  // a new value of the field's type
        if (n.field != nullptr) *n.value = value_for(n.field);
        else *n.value = pick(values_.odd);
        break;
      case 3:
      case 4:  // add (or overwrite) a field of the object's message
        if (n.message != nullptr && n.message->field_count() > 0) {
          const auto* f = n.message->field(static_cast<int>(below(static_cast<std::size_t>(n.message->field_count()))));
          (*n.value)[below(4) == 0 ? f->json_name() : f->name()] = value_for(f);
        } else if (n.value->is_object()) {
          const std::string& w = pick(words_);
          (*n.value)[w.substr(1, w.size() - 2)] = pick(values_.odd);
        }
        break;
      case 5:  // drop a key
        if (n.value->is_object() && !n.value->empty()) {
          auto it = n.value->begin();
          std::advance(it, static_cast<std::ptrdiff_t>(below(n.value->size())));
          n.value->erase(it);
        }
        break;
      case 6:  // wrap in an array, or replace by a child
        if (below(2) == 0) {
          *n.value = json::array({*n.value});
        } else if (n.value->is_structured() && !n.value->empty()) {
          json child = *std::next(n.value->begin(), static_cast<std::ptrdiff_t>(below(n.value->size())));
          *n.value = std::move(child);
        }
        break;
      default:  // a copy of another node
        *n.value = *nodes[below(nodes.size())].value;
        break;
    }
    s = j.dump(below(3) == 0 ? 1 : -1, ' ', false, json::error_handler_t::replace);
  }

  /// A byte-level edit.
  void edit(std::string& s) {
    switch (below(10)) {
      case 0:  // flip one bit
        if (!s.empty()) {
          const std::size_t at = below(s.size());
          s[at] = static_cast<char>(s[at] ^ (1 << below(8)));
        }
        break;
      case 1: {  // one byte becomes a structural or odd one
        static constexpr std::array<char, 16> bytes = {'{', '}', '[', ']', '"', ':', ',', '0', '-', 'e', '.', '\\', '\0',
                                                       '\xff', ' ', 'n'};
        if (!s.empty()) s[below(s.size())] = bytes[below(bytes.size())];
        break;
      }
      case 2:  // a JSON token
        s.insert(pos(s), pick(tokens()));
        break;
      case 3: {  // a schema word, often as a key
        const std::string& w = pick(words_);
        s.insert(pos(s), below(2) ? w : w + ": ");
        break;
      }
      case 4: {  // delete a range
        if (s.empty()) break;
        const std::size_t at = below(s.size());
        const std::size_t len = 1 + below(below(4) == 0 ? s.size() - at : std::min<std::size_t>(16, s.size() - at));
        s.erase(at, len);
        break;
      }
      case 5: {  // splice: a prefix of this with a suffix of another seed
        const std::string& other = pick(seeds_);
        s = s.substr(0, pos(s)) + other.substr(below(other.size() + 1));
        break;
      }
      case 6: {  // duplicate a chunk somewhere else
        if (s.empty()) break;
        const std::size_t at = below(s.size());
        const std::string chunk = s.substr(at, 1 + below(std::min<std::size_t>(64, s.size() - at)));
        s.insert(pos(s), chunk);
        break;
      }
      case 7: {  // a field after an opening brace (duplicates keys the text already has)
        std::vector<std::size_t> braces;
        for (std::size_t i = 0; i < s.size(); ++i)
          if (s[i] == '{') braces.push_back(i + 1);
        if (braces.empty()) break;
        const std::string& w = pick(words_);
        const std::string v = below(2) ? pick(tokens()) : pick(values_.odd).dump();
        s.insert(braces[below(braces.size())], w + ": " + v + ",");
        break;
      }
      case 8: {  // swap a number for another
        std::vector<std::pair<std::size_t, std::size_t>> numbers;
        for (std::size_t i = 0; i < s.size();) {
          if ((s[i] >= '0' && s[i] <= '9') || s[i] == '-') {
            std::size_t j = i + 1;
            while (j < s.size() && std::string_view("0123456789.eE+-").find(s[j]) != std::string_view::npos) ++j;
            numbers.emplace_back(i, j - i);
            i = j;
          } else {
            ++i;
          }
        }
        if (numbers.empty()) break;
        const auto [at, len] = pick(numbers);
        s.replace(at, len, tokens()[19 + below(tokens().size() - 19)]);  // from "1e999" on
        break;
      }
      default: {  // a long run of one byte (nesting, long numbers and strings)
        static constexpr std::array<char, 6> runs = {'[', '{', '9', ' ', '"', '0'};
        s.insert(pos(s), std::string(1 + below(3000), runs[below(runs.size())]));
        break;
      }
    }
  }

  std::vector<std::string> seeds_;
  std::mt19937_64 rng_;
  std::size_t max_len_;
  std::vector<std::string> words_;
  Values values_;
  std::string prev_;
};

struct Tally {
  std::array<long, 3> verdicts{};
  long runs = 0;
  double slowest_ms = 0;
  std::size_t slowest_bytes = 0;
};

void run_one(const std::string& input, const Options& o, Tally& t, const std::string& label) {
  if (o.trace) {
    std::fprintf(stderr, "run %s\n", label.c_str());
    std::fflush(stderr);
  }
  const auto t0 = std::chrono::steady_clock::now();
  // The entry point libFuzzer calls, then the same body for its verdict.
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  const Verdict v = check_scene_input(input);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++t.verdicts[static_cast<std::size_t>(v)];
  ++t.runs;
  if (ms > t.slowest_ms) {
    t.slowest_ms = ms;
    t.slowest_bytes = input.size();
  }
  if (ms > o.slow_ms) {
    std::fprintf(stderr, "fuzz_scene: FINDING: input %s (%zu bytes) took %.0f ms (limit %.0f ms)\n", label.c_str(),
                 input.size(), ms, o.slow_ms);
    std::abort();
  }
}

}  // namespace
}  // namespace qdstar::fuzz

int main(int argc, char** argv) {
  using namespace qdstar::fuzz;
  const Options o = parse_args(argc, argv);
  const std::vector<std::string> seeds = load_corpus(o.corpus);
  if (seeds.empty()) usage("no corpus: give --corpus DIR or files");

  if (o.only >= 0) {
    Mutator m(seeds, o.seed, o.max_len);
    std::string s;
    for (long k = 0; k <= o.only; ++k) s = m.next();
    std::ofstream(o.write, std::ios::binary) << s;
    std::printf("fuzz_scene: mutant %ld of seed %llu (%zu bytes) written to %s\n", o.only,
                static_cast<unsigned long long>(o.seed), s.size(), o.write.string().c_str());
    return 0;
  }

  const auto t0 = std::chrono::steady_clock::now();
  Tally t;
  for (std::size_t i = 0; i < seeds.size(); ++i) run_one(seeds[i], o, t, "corpus " + std::to_string(i));
  const Tally corpus = t;
  Mutator m(seeds, o.seed, o.max_len);
  for (long k = 0; k < o.runs; ++k) run_one(m.next(), o, t, std::to_string(k));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("fuzz_scene: %ld inputs (%zu corpus files, %ld mutants of seed %llu) in %.2f s (%.0f/s), no findings\n",
              t.runs, seeds.size(), o.runs, static_cast<unsigned long long>(o.seed), s, static_cast<double>(t.runs) / s);
  std::printf("  corpus:  %ld refused by the parser, %ld by validation, %ld accepted\n", corpus.verdicts[0],
              corpus.verdicts[1], corpus.verdicts[2]);
  std::printf("  all:     %ld refused by the parser, %ld by validation, %ld accepted\n", t.verdicts[0], t.verdicts[1],
              t.verdicts[2]);
  std::printf("  slowest: %.1f ms (%zu bytes)\n", t.slowest_ms, t.slowest_bytes);
  return 0;
}
