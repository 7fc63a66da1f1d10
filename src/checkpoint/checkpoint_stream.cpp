#include "checkpoint/detail/checkpoint_stream.hpp"

#include <array>
#include <bit>
#include <cstring>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/detail/checkpoint_checks.hpp"
#include "checkpoint/detail/checkpoint_schema.hpp"

namespace vt {

// Raw bytes in memory order are the stream's little-endian: the readers and
// writers of a stream are one binary on one machine.
static_assert(std::endian::native == std::endian::little);

namespace {

enum class Element : std::uint8_t { F64 = 1, I64 = 2, I32 = 3, I8 = 4, Text = 5, Fill = 6 };

template <class T> constexpr Element element_of() {
  if constexpr (std::is_same_v<T, double>) return Element::F64;
  else if constexpr (std::is_same_v<T, std::int64_t>) return Element::I64;
  else if constexpr (std::is_same_v<T, std::int32_t>) return Element::I32;
  else if constexpr (std::is_same_v<T, std::int8_t>) return Element::I8;
  else static_assert(sizeof(T) == 0, "no stream element type for T");
}

// The answer's framing records, besides the schema's fields.
constexpr const char* kAnswer = "answer";
constexpr const char* kAnswerCheckpoint = "checkpoint";
constexpr const char* kAnswerError = "error";
constexpr const char* kMessage = "message";
constexpr const char* kFormat = "header/format";
constexpr const char* kChecksum = "header/checksum";
constexpr const char* kEnd = "end";

// The names, types and counts around the payloads cost a few bytes per
// field; this bounds them all (and the texts that are not in the file).
constexpr std::int64_t kFramingBytes = 1 << 20;

class StreamWriter {
 public:
  StreamWriter(ByteSink& out, std::int64_t format) : out_(out), format_(format) {}

  template <class T, class A> void array(const std::string& name, const std::vector<T, A>& v) {
    record(name, element_of<T>(), v.size(), v.data(), v.size() * sizeof(T));
  }
  template <class T, std::size_t N> void array(const std::string& name, const std::array<T, N>& v) {
    record(name, element_of<T>(), N, v.data(), sizeof v);
  }
  // As the file stores it, so that the stream's reader converts it back as
  // the file's reader does.
  template <class Stored, class T, class A>
  void array_as(const std::string& name, const std::vector<T, A>& v) {
    const std::vector<Stored> stored(v.begin(), v.end());
    array(name, stored);
  }
  template <class A>
  void per_slot(const std::string& name, const std::vector<double, A>& v, const double* shared,
                std::size_t n) {
    if (shared == nullptr) return array(name, v);
    record(name, Element::Fill, n, shared, sizeof(double));
  }
  void value(const std::string& name, const double& v) { record(name, Element::F64, 1, &v, 8); }
  void value(const std::string& name, const std::int64_t& v) {
    record(name, Element::I64, 1, &v, 8);
  }
  void value(const std::string& name, const bool& v) { value(name, std::int64_t{v ? 1 : 0}); }
  template <class E>
    requires std::is_enum_v<E>
  void value(const std::string& name, const E& v) {
    value(name, static_cast<std::int64_t>(v));
  }
  void text(const std::string& name, const std::string& v) {
    record(name, Element::Text, v.size(), v.data(), v.size());
  }
  // Only the fields of the file's format: the reader expects those.
  template <class Fields> void since(std::int64_t format, Fields&& fields) {
    if (format_ >= format) fields();
  }
  // A record says whether the fields follow.
  template <class Fields> void optional(const std::string& name, bool present, Fields&& fields) {
    value(name + "?", std::int64_t{present ? 1 : 0});
    if (present) fields();
  }
  void require(bool, const char*) const {}
  void stages(const std::vector<StageRecord>& stages) { write_stages(*this, stages); }

 private:
  void record(const std::string& name, Element type, std::uint64_t count, const void* payload,
              std::size_t bytes) {
    const auto length = static_cast<std::uint8_t>(name.size());
    std::array<char, 1 + 255 + 1 + 8> head{};
    head[0] = static_cast<char>(length);
    std::memcpy(head.data() + 1, name.data(), length);
    head[1 + length] = static_cast<char>(type);
    std::memcpy(head.data() + 2 + length, &count, 8);
    out_.write(head.data(), 2u + length + 8u);
    if (bytes > 0) out_.write(payload, bytes);
  }

  ByteSink& out_;
  std::int64_t format_;
};

// Printable text only: a message ends up on a terminal.
std::string without_controls(std::string text) {
  for (char& c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return text;
}

class StreamReader {
 public:
  StreamReader(ByteSource& in, std::string path, std::int64_t file_bytes)
      : in_(in), path_(std::move(path)), file_bytes_(file_bytes),
        budget_(file_bytes + kFramingBytes) {}

  void set_format(std::int64_t format) { format_ = format; }

  template <class T, class A> void array(const std::string& name, std::vector<T, A>& v) {
    v.resize(count_of(name, element_of<T>(), sizeof(T)));
    payload(v.data(), v.size() * sizeof(T));
  }
  template <class T, std::size_t N> void array(const std::string& name, std::array<T, N>& v) {
    if (count_of(name, element_of<T>(), sizeof(T)) != N)
      corrupt(fmt::format("'{}' must hold {} values", name, N));
    payload(v.data(), sizeof v);
  }
  template <class Stored, class T, class A>
  void array_as(const std::string& name, std::vector<T, A>& v) {
    std::vector<Stored> stored;
    array(name, stored);
    assign_stored(*this, name, stored, v);
  }
  // A fill stands for as many copies as an array of the file could hold.
  template <class A>
  void per_slot(const std::string& name, std::vector<double, A>& v, const double*, std::size_t) {
    const Element type = head(name);
    if (type == Element::F64) return array_rest(name, v);
    if (type != Element::Fill) corrupt(fmt::format("'{}' has the wrong type", name));
    const std::uint64_t n = count();
    if (n > static_cast<std::uint64_t>(file_bytes_) / sizeof(double))
      corrupt(fmt::format("'{}' claims {} values, more than the file can hold", name, n));
    double shared = 0.0;
    payload(&shared, sizeof shared);
    v.assign(static_cast<std::size_t>(n), shared);
  }
  void value(const std::string& name, double& v) { scalar(name, Element::F64, v); }
  void value(const std::string& name, std::int64_t& v) { scalar(name, Element::I64, v); }
  void value(const std::string& name, bool& v) {
    std::int64_t i = 0;
    value(name, i);
    v = i != 0;
  }
  template <class E>
    requires std::is_enum_v<E>
  void value(const std::string& name, E& v) {
    std::int64_t i = 0;
    value(name, i);
    v = static_cast<E>(i);
  }
  void text(const std::string& name, std::string& v) {
    v.resize(count_of(name, Element::Text, 1));
    payload(v.data(), v.size());
  }
  template <class Fields> void since(std::int64_t format, Fields&& fields) {
    if (format_ >= format) fields();
  }
  template <class Fields> void optional(const std::string& name, bool, Fields&& fields) {
    std::int64_t present = 0;
    value(name + "?", present);
    if (present != 0 && present != 1) corrupt(fmt::format("'{}?' is neither 0 nor 1", name));
    if (present == 1) fields();
  }
  void require(bool condition, const char* why) const {
    if (!condition) corrupt(why);
  }
  void stages(std::vector<StageRecord>& stages) { read_stages(*this, stages); }
  [[noreturn]] void corrupt(const std::string& why) const {
    throw CheckpointError(
        fmt::format("{}: the checkpoint reader's answer is malformed: {}", path_, why));
  }

 private:
  // The next record's name must be `name`; returns its type.
  Element head(const std::string& name) {
    std::uint8_t length = 0;
    take(&length, 1);
    std::array<char, 255> got{};
    take(got.data(), length);
    if (std::string_view(got.data(), length) != name)
      corrupt(fmt::format("expected '{}', got '{}'", name,
                          without_controls(std::string(got.data(), length))));
    std::uint8_t type = 0;
    take(&type, 1);
    return static_cast<Element>(type);
  }
  std::uint64_t count() {
    std::uint64_t n = 0;
    take(&n, 8);
    return n;
  }
  std::size_t count_of(const std::string& name, Element type, std::size_t element) {
    if (head(name) != type) corrupt(fmt::format("'{}' has the wrong type", name));
    return checked_count(name, element);
  }
  // The payload must fit in what is left of the budget: no allocation for
  // more than the file holds.
  std::size_t checked_count(const std::string& name, std::size_t element) {
    const std::uint64_t n = count();
    if (n > static_cast<std::uint64_t>(budget_) / element)
      corrupt(fmt::format("'{}' claims {} values, more than the file holds", name, n));
    return static_cast<std::size_t>(n);
  }
  template <class T, class A> void array_rest(const std::string& name, std::vector<T, A>& v) {
    v.resize(checked_count(name, sizeof(T)));
    payload(v.data(), v.size() * sizeof(T));
  }
  template <class T> void scalar(const std::string& name, Element type, T& v) {
    if (count_of(name, type, sizeof(T)) != 1) corrupt(fmt::format("'{}' must hold one value", name));
    payload(&v, sizeof v);
  }
  void payload(void* data, std::size_t bytes) {
    if (static_cast<std::int64_t>(bytes) > budget_) corrupt("more bytes than the file holds");
    budget_ -= static_cast<std::int64_t>(bytes);
    take(data, bytes);
  }
  void take(void* data, std::size_t bytes) {
    if (bytes > 0) in_.read(data, bytes);
  }

  ByteSource& in_;
  std::string path_;
  std::int64_t file_bytes_;
  std::int64_t budget_;  // payload bytes still allowed
  std::int64_t format_ = 0;
};

bool is_checksum(const std::string& text) {
  return text.size() == 16 && text.find_first_not_of("0123456789abcdef") == std::string::npos;
}

SealedHeader read_header(StreamReader& r) {
  SealedHeader header;
  r.value(kFormat, header.format);
  if (header.format < kOldestCheckpointFormat || header.format > kCheckpointFormat)
    r.corrupt(fmt::format("format {}", header.format));
  r.text(kChecksum, header.checksum);
  if (!is_checksum(header.checksum)) r.corrupt("the checksum is not 16 hex digits");
  r.set_format(header.format);
  return header;
}

VerifiedCheckpoint read_checkpoint_answer(StreamReader& r, const std::string& path,
                                          std::int64_t file_bytes) {
  const SealedHeader header = read_header(r);
  CheckpointParts parts = read_parts(r);
  std::string end;
  r.text(kEnd, end);
  if (!end.empty()) r.corrupt("'end' is not empty");
  Checkpoint c = checked_checkpoint(parts, path);
  return {std::move(c), std::move(parts.labels), header, file_bytes};
}

}  // namespace

void write_checkpoint_stream(ByteSink& out, VerifiedCheckpoint& v) {
  StreamWriter w(out, v.header.format);
  w.text(kAnswer, kAnswerCheckpoint);
  w.value(kFormat, v.header.format);
  w.text(kChecksum, v.header.checksum);
  visit_labels(w, v.labels);
  Checkpoint& c = v.checkpoint;
  SphereMasses masses = SphereMasses::of(c.sim.particles);
  visit_state(w, c.sim, c.protocol, c.record, masses);
  NeighborState neighbors{c.sim.neighbors.skin(), c.sim.neighbors.reorder_every(),
                          c.sim.neighbors.last_build()};
  visit_neighbors(w, neighbors);
  w.text(kEnd, "");
}

void write_error_stream(ByteSink& out, const std::string& message) {
  StreamWriter w(out, 0);
  w.text(kAnswer, kAnswerError);
  w.text(kMessage, message.substr(0, kStreamMessageBytes));
}

StreamAnswer read_checkpoint_stream(ByteSource& in, const std::string& path,
                                    std::int64_t file_bytes) {
  StreamReader r(in, path, file_bytes);
  std::string answer;
  r.text(kAnswer, answer);
  if (answer == kAnswerCheckpoint) return {read_checkpoint_answer(r, path, file_bytes), {}};
  if (answer != kAnswerError) r.corrupt(fmt::format("answer '{}'", without_controls(answer)));
  std::string message;
  r.text(kMessage, message);
  if (message.size() > kStreamMessageBytes) r.corrupt("the error message is too long");
  return {std::nullopt, without_controls(std::move(message))};
}

}  // namespace vt
