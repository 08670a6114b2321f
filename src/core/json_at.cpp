// JSON text to a DOM with a nesting limit (core/json_at.h), in time linear in the text.
//
// nlohmann's callback parser (json::parse(text, callback)) would check the
// depth too, but its end_object scans the parent's elements each time, which
// made a scene of n listed objects take O(n^2). Here the plain DOM builder is
// wrapped by a SAX handler that counts the open containers: the events, and so
// every error and the point where it is raised, are those of json::parse. The
// handler also hands a streamed array's elements over one by one, each built
// by a DOM builder of its own (JsonArrayStream).
#include "volsample/core/json_at.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <utility>

namespace vs {

namespace {

using nlohmann::json;

class DepthGuardedDom {
 public:
  using Dom = nlohmann::detail::json_sax_dom_parser<json>;

  DepthGuardedDom(json& result, int maxDepth, JsonArrayStream* stream)
      : root_(result), dom_(result), maxDepth_(maxDepth), stream_(stream) {}

  // The callback parser's depth: the containers open at each event. Refused
  // where it exceeds the limit, as the old callback did: a value, key or
  // container start inside more than maxDepth open containers.
  bool null() {
    return value([](Dom& d) { return d.null(); });
  }
  bool boolean(bool v) {
    return value([&](Dom& d) { return d.boolean(v); });
  }
  bool number_integer(json::number_integer_t v) {
    return value([&](Dom& d) { return d.number_integer(v); });
  }
  bool number_unsigned(json::number_unsigned_t v) {
    return value([&](Dom& d) { return d.number_unsigned(v); });
  }
  bool number_float(json::number_float_t v, const json::string_t& s) {
    return value([&](Dom& d) { return d.number_float(v, s); });
  }
  bool string(json::string_t& v) {
    return value([&](Dom& d) { return d.string(v); });
  }
  bool binary(json::binary_t& v) {
    return value([&](Dom& d) { return d.binary(v); });
  }
  bool start_object(std::size_t n) {
    return start(false, [&](Dom& d) { return d.start_object(n); });
  }
  bool start_array(std::size_t n) {
    return start(true, [&](Dom& d) { return d.start_array(n); });
  }
  bool key(json::string_t& k) {
    armed_ = false;
    guard();
    if (streaming_ && open_ >= 3) return element_->key(k);
    // A key of the top-level object: the streamed array's?
    armed_ = stream_ && open_ == 1 && k == stream_->key;
    return dom_.key(k);
  }
  bool end_object() {
    return end([](Dom& d) { return d.end_object(); });
  }
  bool end_array() {
    return end([](Dom& d) { return d.end_array(); });
  }
  template <class Exception>
  bool parse_error(std::size_t position, const std::string& token, const Exception& e) {
    return dom_.parse_error(position, token, e);  // throws e
  }

 private:
  void guard() const {
    if (open_ > maxDepth_)
      throw Error(fmt::format("invalid JSON: nested more than {} levels deep", maxDepth_));
  }
  // The streamed array's value follows its key: begin, or tell the stream it is no array.
  void disarm(bool isArray) {
    if (!std::exchange(armed_, false)) return;
    if (!isArray)
      stream_->begin(nullptr);
    else
      streaming_ = stream_->begin(&root_);
  }
  void newElement() {
    element_.reset();
    elementValue_ = json();
    element_.emplace(elementValue_);
  }
  void finishElement() {
    element_.reset();
    stream_->element(std::move(elementValue_), index_++);
    elementValue_ = json();
  }
  template <class F>
  bool value(F&& f) {
    disarm(false);
    guard();
    if (!streaming_ || open_ < 2) return f(dom_);
    if (open_ == 2) newElement();
    const bool ok = f(*element_);
    if (open_ == 2) finishElement();
    return ok;
  }
  template <class F>
  bool start(bool isArray, F&& f) {
    disarm(isArray);
    guard();
    if (!streaming_ || open_ < 2) return ++open_, f(dom_);
    if (open_ == 2) newElement();
    return ++open_, f(*element_);
  }
  template <class F>
  bool end(F&& f) {
    --open_;
    if (!streaming_ || open_ < 2) {
      if (streaming_ && open_ == 1) streaming_ = false;  // the streamed array's end
      return f(dom_);
    }
    const bool ok = f(*element_);
    if (open_ == 2) finishElement();
    return ok;
  }

  json& root_;
  Dom dom_;
  int maxDepth_;
  JsonArrayStream* stream_;
  int open_ = 0;
  bool armed_ = false;      // the last event was the streamed array's key
  bool streaming_ = false;  // inside the streamed array
  json elementValue_;       // the element being read, and its builder
  std::optional<Dom> element_;
  std::size_t index_ = 0;
};

}  // namespace

json parseJsonText(const std::string& text, int maxDepth, JsonArrayStream* stream) {
  json j;
  try {
    DepthGuardedDom sax(j, maxDepth, stream);
    json::sax_parse(text, &sax);
  } catch (const json::exception& e) {
    // parse_error carries "line L, column C"; out_of_range (e.g. 1e999) only the token.
    std::string msg = e.what();
    if (auto p = msg.find("] "); p != std::string::npos) msg = msg.substr(p + 2);
    // out_of_range names only the token; find it in the text for a line and column.
    if (auto q = msg.find("parsing '"); q != std::string::npos && e.id == 406) {
      const std::string token = msg.substr(q + 9, msg.find('\'', q + 9) - (q + 9));
      if (auto at = text.find(token); at != std::string::npos) {
        const auto line = 1 + std::count(text.begin(), text.begin() + long(at), '\n');
        const auto lineStart = text.rfind('\n', at);
        const auto column = at - (lineStart == std::string::npos ? 0 : lineStart + 1) + 1;
        msg = fmt::format("line {}, column {}: {}", line, column, msg);
      }
    }
    throw Error(fmt::format("invalid JSON: {}", msg));
  }
  return j;
}

}  // namespace vs
