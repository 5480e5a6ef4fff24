// VTK XML scanning and DataArray decoding (see vtk_xml.hpp for the binary layouts).
#include "core/vtk_xml.hpp"

#include <lzma.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace softdeca::vtk {

const std::string* XmlElement::attribute(const std::string& key) const {
  auto it = attributes.find(key);
  return it == attributes.end() ? nullptr : &it->second;
}

const XmlElement* XmlElement::child(const std::string& tag) const {
  for (const auto& c : children)
    if (c.name == tag) return &c;
  return nullptr;
}

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && is_space(s[a])) ++a;
  while (b > a && is_space(s[b - 1])) --b;
  return s.substr(a, b - a);
}

// Replaces the five predefined XML entities and numeric character references (ASCII only:
// VTK names and numbers never need more).
std::string decode_entities(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const std::size_t semi = s.find(';', i);
    if (semi == std::string_view::npos) {
      out += s[i];
      continue;
    }
    const std::string_view ent = s.substr(i + 1, semi - i - 1);
    char c = 0;
    if (ent == "lt") c = '<';
    else if (ent == "gt") c = '>';
    else if (ent == "amp") c = '&';
    else if (ent == "quot") c = '"';
    else if (ent == "apos") c = '\'';
    else if (ent.size() > 1 && ent[0] == '#') {
      const bool hex = ent[1] == 'x' || ent[1] == 'X';
      const long code = std::strtol(std::string(ent.substr(hex ? 2 : 1)).c_str(), nullptr, hex ? 16 : 10);
      if (code > 0 && code < 128) c = static_cast<char>(code);
    }
    if (c == 0) {
      out += s[i];
      continue;
    }
    out += c;
    i = semi;
  }
  return out;
}

// Recursive-descent scanner over the file's bytes. Stops at <AppendedData>: what follows is
// binary (raw) or one base64 run, never XML that needs parsing.
class Scanner {
 public:
  Scanner(VtkXmlFile& v) : v_(v), s_(v.bytes) {}

  XmlElement document() {
    skip_misc();
    if (p_ >= s_.size() || s_[p_] != '<')
      throw InputError(v_.file, "VTKFile", "no XML element found (expected a VTK XML file)");
    XmlElement root = element();
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(v_.file, where, what + " at byte " + std::to_string(p_));
  }
  bool starts(const char* lit) const { return s_.compare(p_, std::strlen(lit), lit) == 0; }
  void skip_ws() {
    while (p_ < s_.size() && is_space(s_[p_])) ++p_;
  }
  void skip_past(const char* end, const std::string& where) {
    const std::size_t q = s_.find(end, p_);
    if (q == std::string::npos) fail(where, std::string("file ends before '") + end + "' (expected complete XML)");
    p_ = q + std::strlen(end);
  }
  // Declarations, processing instructions and comments between elements.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<?")) skip_past("?>", "<?xml");
      else if (starts("<!--")) skip_past("-->", "comment");
      else if (starts("<!")) skip_past(">", "<!DOCTYPE");
      else return;
    }
  }
  std::string name() {
    const std::size_t a = p_;
    while (p_ < s_.size() && !is_space(s_[p_]) && s_[p_] != '>' && s_[p_] != '/' && s_[p_] != '=') ++p_;
    return s_.substr(a, p_ - a);
  }

  XmlElement element() {
    XmlElement e;
    ++p_;  // '<'
    e.name = name();
    if (e.name.empty()) fail("XML", "empty tag name (expected an element)");
    // Attributes up to '>' or '/>'.
    for (;;) {
      skip_ws();
      if (p_ >= s_.size()) fail(e.name, "file ends inside the tag (expected '>')");
      if (starts("/>")) {
        p_ += 2;
        return e;
      }
      if (s_[p_] == '>') {
        ++p_;
        break;
      }
      const std::string key = name();
      skip_ws();
      if (key.empty() || p_ >= s_.size() || s_[p_] != '=') fail(e.name, "malformed attribute (expected name=\"value\")");
      ++p_;
      skip_ws();
      if (p_ >= s_.size() || (s_[p_] != '"' && s_[p_] != '\'')) fail(e.name + "." + key, "unquoted attribute value (expected \"...\")");
      const char quote = s_[p_++];
      const std::size_t end = s_.find(quote, p_);
      if (end == std::string::npos) fail(e.name + "." + key, "file ends inside an attribute value (expected a closing quote)");
      e.attributes[key] = decode_entities(std::string_view(s_).substr(p_, end - p_));
      p_ = end + 1;
    }
    if (e.name == "AppendedData") {
      appended(e);
      return e;
    }
    // Content: text, comments, CDATA and children up to </name>.
    for (;;) {
      if (p_ >= s_.size()) fail(e.name, "file ends inside the element (expected </" + e.name + ">)");
      if (s_[p_] != '<') {
        const std::size_t q = std::min(s_.find('<', p_), s_.size());
        e.text += decode_entities(std::string_view(s_).substr(p_, q - p_));
        p_ = q;
      } else if (starts("</")) {
        p_ += 2;
        const std::string closing = name();
        skip_ws();
        if (closing != e.name || p_ >= s_.size() || s_[p_] != '>')
          fail(e.name, "closed by </" + closing + "> (expected </" + e.name + ">)");
        ++p_;
        return e;
      } else if (starts("<!--")) {
        skip_past("-->", "comment");
      } else if (starts("<![CDATA[")) {
        p_ += 9;
        const std::size_t q = s_.find("]]>", p_);
        if (q == std::string::npos) fail(e.name, "file ends inside CDATA (expected ']]>')");
        e.text += s_.substr(p_, q - p_);
        p_ = q + 3;
      } else if (starts("<?")) {
        skip_past("?>", e.name);
      } else {
        e.children.push_back(element());
        if (stopped_) return e;
      }
    }
  }

  // <AppendedData encoding="raw|base64"> then whitespace, '_' and the data.
  void appended(const XmlElement& e) {
    const std::string* enc = e.attribute("encoding");
    v_.appended_encoding = enc ? trim(*enc) : "raw";
    if (v_.appended_encoding != "raw" && v_.appended_encoding != "base64")
      fail("AppendedData.encoding", "'" + v_.appended_encoding + "' (expected raw or base64)");
    skip_ws();
    if (p_ >= s_.size() || s_[p_] != '_') fail("AppendedData", "no '_' before the data (expected VTK's marker)");
    ++p_;
    std::string_view rest = std::string_view(s_).substr(p_);
    if (v_.appended_encoding == "base64") {
      std::size_t n = 0;
      while (n < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[n])) || rest[n] == '+' ||
                                 rest[n] == '/' || rest[n] == '='))
        ++n;
      rest = rest.substr(0, n);
    }
    v_.has_appended = true;
    v_.appended_begin = p_;
    v_.appended_size = rest.size();
    stopped_ = true;
  }

  VtkXmlFile& v_;
  const std::string& s_;
  std::size_t p_ = 0;
  bool stopped_ = false;
};

// A non-negative integer attribute such as offset="300   " (VTK pads with spaces).
std::uint64_t parse_count(const std::string& value, const std::string& file, const std::string& field) {
  const std::string t = trim(value);
  if (t.empty() || t.size() > 19 || !std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw InputError(file, field, "'" + value + "' (expected a non-negative integer)");
  return std::stoull(t);
}

void collect_appended_offsets(const VtkXmlFile& v, const XmlElement& e, std::vector<std::uint64_t>* out) {
  if (e.name == "DataArray") {
    const std::string* f = e.attribute("format");
    const std::string* off = e.attribute("offset");
    if (f && trim(*f) == "appended" && off) out->push_back(parse_count(*off, v.file, "DataArray.offset"));
  }
  for (const auto& c : e.children) collect_appended_offsets(v, c, out);
}

struct ScalarType {
  const char* name;
  int bytes;
  bool integer;
  bool is_signed;
};
constexpr ScalarType kTypes[] = {
    {"Int8", 1, true, true},    {"UInt8", 1, true, false},  {"Int16", 2, true, true},
    {"UInt16", 2, true, false}, {"Int32", 4, true, true},   {"UInt32", 4, true, false},
    {"Int64", 8, true, true},   {"UInt64", 8, true, false}, {"Float32", 4, false, true},
    {"Float64", 8, false, true}};

const ScalarType& scalar_type(const VtkXmlFile& v, const XmlElement& a, const std::string& field) {
  const std::string* t = a.attribute("type");
  if (!t) throw InputError(v.file, field, "DataArray without a type (expected e.g. type=\"Float64\")");
  const std::string name = trim(*t);
  for (const auto& st : kTypes)
    if (name == st.name) return st;
  throw InputError(v.file, field, "type '" + name + "' (expected Int8..Int64, UInt8..UInt64, Float32 or Float64)");
}

// Little- or big-endian unsigned integer of `bytes` bytes at p.
std::uint64_t load_uint(const std::uint8_t* p, int bytes, bool big_endian) {
  std::uint64_t x = 0;
  for (int i = 0; i < bytes; ++i) {
    const int k = big_endian ? i : bytes - 1 - i;
    x = (x << 8) | p[k];
  }
  return x;
}

// One compressed block -> exactly `size` bytes at dst, or InputError.
void inflate_block(const VtkXmlFile& v, const std::string& field, std::size_t block, const std::uint8_t* src,
                   std::size_t csize, std::uint8_t* dst, std::size_t size) {
  const std::string what = "compressed block " + std::to_string(block);
  if (v.compressor == "vtkZLibDataCompressor") {
    uLongf produced = static_cast<uLongf>(size);
    const int rc = uncompress(dst, &produced, src, static_cast<uLong>(csize));
    if (rc != Z_OK || produced != size)
      throw InputError(v.file, field, what + ": zlib failed (" + std::string(rc == Z_OK ? "wrong size" : zError(rc)) +
                                          "; expected zlib data inflating to " + std::to_string(size) + " bytes)");
    return;
  }
  // vtkLZMADataCompressor writes each block as an .xz stream (lzma_easy_encoder); the auto
  // decoder also takes the older .lzma format.
  lzma_stream strm = LZMA_STREAM_INIT;
  if (lzma_auto_decoder(&strm, UINT64_MAX, 0) != LZMA_OK)
    throw std::runtime_error("liblzma: cannot create a decoder");
  strm.next_in = src;
  strm.avail_in = csize;
  strm.next_out = dst;
  strm.avail_out = size;
  const lzma_ret rc = lzma_code(&strm, LZMA_FINISH);
  const std::size_t produced = size - strm.avail_out;
  lzma_end(&strm);
  if (rc != LZMA_STREAM_END || produced != size)
    throw InputError(v.file, field, what + ": LZMA failed (liblzma code " + std::to_string(rc) +
                                        "; expected an .xz stream inflating to " + std::to_string(size) + " bytes)");
}

// Strips the header and inflates: the array's data bytes. `n` bytes are available at p; with
// `exact` they must all belong to this array (inline and base64 data).
std::vector<std::uint8_t> unpack(const VtkXmlFile& v, const std::string& field, const std::uint8_t* p, std::size_t n,
                                 bool exact) {
  const int hb = v.header_bytes;
  auto word = [&](std::size_t i) {
    if ((i + 1) * hb > n)
      throw InputError(v.file, field, "data truncated inside its header (expected " + std::to_string((i + 1) * hb) +
                                          " header bytes, " + std::to_string(n) + " present)");
    return load_uint(p + i * hb, hb, v.big_endian);
  };
  auto check_extent = [&](std::uint64_t used) {
    if (used > n)
      throw InputError(v.file, field, "data truncated (header announces " + std::to_string(used) + " bytes, " +
                                          std::to_string(n) + " present)");
    if (exact && used != n)
      throw InputError(v.file, field, "wrong size: " + std::to_string(n) + " bytes where the header announces " +
                                          std::to_string(used) + " (expected equal)");
  };
  auto truncated = [&](const std::string& what) {
    throw InputError(v.file, field, "data truncated: " + what + ", " + std::to_string(n) + " bytes present");
  };
  if (v.compressor.empty()) {
    const std::uint64_t nbytes = word(0);
    if (nbytes > n - hb) truncated("header announces " + std::to_string(nbytes) + " data bytes");
    check_extent(hb + nbytes);
    return std::vector<std::uint8_t>(p + hb, p + hb + nbytes);
  }
  const std::uint64_t nblocks = word(0), block_size = word(1), last_size = word(2);
  if (nblocks > n / hb) truncated("header announces " + std::to_string(nblocks) + " blocks");
  std::uint64_t compressed = 0;
  for (std::uint64_t b = 0; b < nblocks; ++b) {
    compressed += word(3 + b);
    if (compressed > n) truncated("compressed sizes add up to more than the file");
  }
  const std::uint64_t header = (3 + nblocks) * hb;
  check_extent(header + compressed);
  if (nblocks > 0 && (block_size == 0 || last_size > block_size || block_size > (std::uint64_t{1} << 32)))
    throw InputError(v.file, field, "compression header: block size " + std::to_string(block_size) +
                                        ", last block " + std::to_string(last_size) +
                                        " (expected 0 < last block size <= block size <= 2^32)");
  const std::uint64_t last = last_size == 0 ? block_size : last_size;
  const std::uint64_t total = nblocks == 0 ? 0 : (nblocks - 1) * block_size + last;
  // Neither zlib nor xz reaches 1:16384 on real data: a bigger claim is a corrupt header, and
  // would otherwise be allocated before the first block fails.
  if (total > 16384 * compressed + (1u << 20))
    throw InputError(v.file, field, "compression header announces " + std::to_string(total) + " bytes from " +
                                        std::to_string(compressed) + " compressed (expected a plausible ratio)");
  std::vector<std::uint8_t> out(total);
  const std::uint8_t* src = p + header;
  for (std::uint64_t b = 0; b < nblocks; ++b) {
    const std::size_t csize = word(3 + b);
    const std::size_t size = b + 1 == nblocks ? last : block_size;
    inflate_block(v, field, b, src, csize, out.data() + b * block_size, size);
    src += csize;
  }
  return out;
}

// The data bytes of a binary or appended array.
std::vector<std::uint8_t> binary_bytes(const VtkXmlFile& v, const XmlElement& a, const std::string& field,
                                       const std::string& format) {
  if (format == "binary") {
    const std::vector<std::uint8_t> raw = decode_base64(a.text, v.file, field);
    return unpack(v, field, raw.data(), raw.size(), true);
  }
  if (!v.has_appended) throw InputError(v.file, field, "format=\"appended\" but no <AppendedData> (expected one)");
  const std::string* off = a.attribute("offset");
  if (!off) throw InputError(v.file, field, "appended array without offset (expected offset=\"N\")");
  const std::uint64_t offset = parse_count(*off, v.file, field + ".offset");
  if (offset > v.appended().size())
    throw InputError(v.file, field, "offset " + std::to_string(offset) + " beyond the " +
                                        std::to_string(v.appended().size()) + " appended bytes (expected inside)");
  if (v.appended_encoding == "raw") {
    const auto* p = reinterpret_cast<const std::uint8_t*>(v.appended().data()) + offset;
    return unpack(v, field, p, v.appended().size() - offset, false);
  }
  // base64: this array's run ends where the next one starts.
  std::vector<std::uint64_t> offsets;
  collect_appended_offsets(v, v.root, &offsets);
  std::uint64_t end = v.appended().size();
  for (std::uint64_t o : offsets)
    if (o > offset && o < end) end = o;
  const std::vector<std::uint8_t> raw = decode_base64(v.appended().substr(offset, end - offset), v.file, field);
  return unpack(v, field, raw.data(), raw.size(), true);
}

std::string format_of(const VtkXmlFile& v, const XmlElement& a, const std::string& field) {
  const std::string* f = a.attribute("format");
  const std::string format = f ? trim(*f) : "ascii";
  if (format != "ascii" && format != "binary" && format != "appended")
    throw InputError(v.file, field, "format '" + format + "' (expected ascii, binary or appended)");
  return format;
}

// Decodes every value of `a` with `convert(type, bytes)` (binary) or `parse(token)` (ascii).
template <typename T, typename FromBytes, typename FromText>
std::vector<T> read_values(const VtkXmlFile& v, const XmlElement& a, const std::string& field, FromBytes from_bytes,
                           FromText from_text) {
  const ScalarType& st = scalar_type(v, a, field);
  const std::string format = format_of(v, a, field);
  std::vector<T> out;
  if (format == "ascii") {
    std::istringstream is(a.text);
    std::string tok;
    while (is >> tok) {
      T x;
      if (!from_text(tok, st, &x))
        throw InputError(v.file, field, "value " + std::to_string(out.size()) + " '" + tok + "' (expected a " +
                                            std::string(st.name) + " number)");
      out.push_back(x);
    }
    return out;
  }
  const std::vector<std::uint8_t> bytes = binary_bytes(v, a, field, format);
  if (bytes.size() % st.bytes != 0)
    throw InputError(v.file, field, "wrong size: " + std::to_string(bytes.size()) + " bytes (expected a multiple of " +
                                        std::to_string(st.bytes) + " for " + st.name + ")");
  out.resize(bytes.size() / st.bytes);
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = from_bytes(st, load_uint(bytes.data() + i * st.bytes, st.bytes, v.big_endian));
  return out;
}

// Reinterprets the `st.bytes` low bytes of `bits` as the type st.
double bits_to_double(const ScalarType& st, std::uint64_t bits) {
  if (!st.integer) {
    if (st.bytes == 4) {
      const auto b = static_cast<std::uint32_t>(bits);
      float f;
      std::memcpy(&f, &b, 4);
      return f;
    }
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  if (!st.is_signed) return static_cast<double>(bits);
  const int shift = 64 - 8 * st.bytes;  // sign-extend
  return static_cast<double>(static_cast<std::int64_t>(bits << shift) >> shift);
}

}  // namespace

std::vector<std::uint8_t> decode_base64(std::string_view text, const std::string& file, const std::string& field) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    if (c == '=') return 64;
    return -1;
  };
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  int group[4];
  int k = 0;
  std::size_t count = 0;
  for (char c : text) {
    if (is_space(c)) continue;
    const int x = value(c);
    if (x < 0)
      throw InputError(file, field, "character '" + std::string(1, c) + "' at base64 position " +
                                        std::to_string(count) + " (expected A-Z a-z 0-9 + / =)");
    ++count;
    group[k++] = x;
    if (k < 4) continue;
    k = 0;
    // A group "ab==" carries 1 byte, "abc=" 2, "abcd" 3; padding only at its end.
    const int pad = (group[3] == 64) + (group[2] == 64);
    if (group[0] == 64 || group[1] == 64 || (group[2] == 64 && group[3] != 64))
      throw InputError(file, field, "misplaced '=' in base64 group ending at " + std::to_string(count) +
                                        " (expected padding only at a group's end)");
    const std::uint32_t bits = (group[0] << 18) | (group[1] << 12) | ((group[2] & 63) << 6) | (group[3] & 63);
    out.push_back(static_cast<std::uint8_t>(bits >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(bits >> 8));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(bits));
  }
  if (k != 0)
    throw InputError(file, field, "base64 text of " + std::to_string(count) +
                                      " characters (expected a multiple of 4: truncated?)");
  return out;
}

VtkXmlFile read_vtk_xml(const std::string& path) {
  VtkXmlFile v;
  v.file = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the file (expected a readable .vtu)");
  std::ostringstream ss;
  ss << in.rdbuf();
  v.bytes = ss.str();
  Scanner scanner(v);
  v.root = scanner.document();
  if (v.root.name != "VTKFile")
    throw InputError(path, v.root.name, "root element <" + v.root.name + "> (expected <VTKFile>)");
  const std::string* order = v.root.attribute("byte_order");
  const std::string byte_order = order ? trim(*order) : "LittleEndian";
  if (byte_order != "LittleEndian" && byte_order != "BigEndian")
    throw InputError(path, "VTKFile.byte_order", "'" + byte_order + "' (expected LittleEndian or BigEndian)");
  v.big_endian = byte_order == "BigEndian";
  const std::string* header = v.root.attribute("header_type");
  const std::string header_type = header ? trim(*header) : "UInt32";
  if (header_type != "UInt32" && header_type != "UInt64")
    throw InputError(path, "VTKFile.header_type", "'" + header_type + "' (expected UInt32 or UInt64)");
  v.header_bytes = header_type == "UInt64" ? 8 : 4;
  const std::string* comp = v.root.attribute("compressor");
  v.compressor = comp ? trim(*comp) : "";
  if (!v.compressor.empty() && v.compressor != "vtkZLibDataCompressor" && v.compressor != "vtkLZMADataCompressor")
    throw InputError(path, "VTKFile.compressor",
                     "'" + v.compressor + "' (expected vtkZLibDataCompressor, vtkLZMADataCompressor or none)");
  return v;
}

int components_of(const VtkXmlFile& v, const XmlElement& a, const std::string& field) {
  const std::string* c = a.attribute("NumberOfComponents");
  if (!c) return 1;
  const std::uint64_t n = parse_count(*c, v.file, field + ".NumberOfComponents");
  if (n < 1 || n > 1024) throw InputError(v.file, field + ".NumberOfComponents", "expected 1..1024");
  return static_cast<int>(n);
}

std::vector<double> read_reals(const VtkXmlFile& v, const XmlElement& a, const std::string& field) {
  return read_values<double>(
      v, a, field, bits_to_double, [](const std::string& tok, const ScalarType&, double* x) {
        char* end = nullptr;
        *x = std::strtod(tok.c_str(), &end);
        return end && *end == '\0';
      });
}

std::vector<std::int64_t> read_integers(const VtkXmlFile& v, const XmlElement& a, const std::string& field) {
  const ScalarType& st = scalar_type(v, a, field);
  if (!st.integer) throw InputError(v.file, field, "type " + std::string(st.name) + " (expected an integer type)");
  return read_values<std::int64_t>(
      v, a, field,
      [](const ScalarType& t, std::uint64_t bits) -> std::int64_t {
        // A UInt64 above INT64_MAX becomes -1: out of range for every count and index.
        if (!t.is_signed) return bits > static_cast<std::uint64_t>(INT64_MAX) ? -1 : static_cast<std::int64_t>(bits);
        const int shift = 64 - 8 * t.bytes;
        return static_cast<std::int64_t>(bits << shift) >> shift;
      },
      [](const std::string& tok, const ScalarType&, std::int64_t* x) {
        char* end = nullptr;
        errno = 0;
        *x = std::strtoll(tok.c_str(), &end, 10);
        return end && *end == '\0' && errno == 0;
      });
}

std::string encode_base64(const std::uint8_t* p, std::size_t n) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b = (p[i] << 16) | ((i + 1 < n ? p[i + 1] : 0) << 8) | (i + 2 < n ? p[i + 2] : 0);
    out += kAlphabet[(b >> 18) & 63];
    out += kAlphabet[(b >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(b >> 6) & 63] : '=';
    out += i + 2 < n ? kAlphabet[b & 63] : '=';
  }
  return out;
}

EncodedArray encode_array(const std::vector<std::uint8_t>& bytes, int header_bytes, const std::string& compressor,
                          std::size_t block_size) {
  EncodedArray e;
  auto put = [&](std::uint64_t x) {  // little-endian header word
    for (int i = 0; i < header_bytes; ++i) e.header.push_back(static_cast<std::uint8_t>(x >> (8 * i)));
  };
  if (compressor.empty()) {
    put(bytes.size());
    e.data = bytes;
    return e;
  }
  if (block_size == 0) throw std::logic_error("encode_array: block_size 0");
  const std::size_t nblocks = (bytes.size() + block_size - 1) / block_size;
  std::vector<std::uint64_t> sizes;
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::uint8_t* src = bytes.data() + b * block_size;
    const std::size_t len = std::min(block_size, bytes.size() - b * block_size);
    const std::size_t at = e.data.size();
    if (compressor == "vtkZLibDataCompressor") {
      uLongf csize = compressBound(static_cast<uLong>(len));
      e.data.resize(at + csize);
      if (compress2(e.data.data() + at, &csize, src, static_cast<uLong>(len), Z_DEFAULT_COMPRESSION) != Z_OK)
        throw std::runtime_error("zlib compress2 failed");
      e.data.resize(at + csize);
    } else if (compressor == "vtkLZMADataCompressor") {
      // As VTK: lzma_easy_encoder (an .xz stream) at the default preset.
      const std::size_t bound = lzma_stream_buffer_bound(len);
      e.data.resize(at + bound);
      std::size_t pos = at;
      if (lzma_easy_buffer_encode(LZMA_PRESET_DEFAULT, LZMA_CHECK_CRC64, nullptr, src, len, e.data.data(), &pos,
                                  at + bound) != LZMA_OK)
        throw std::runtime_error("liblzma encode failed");
      e.data.resize(pos);
    } else {
      throw std::logic_error("encode_array: unknown compressor " + compressor);
    }
    sizes.push_back(e.data.size() - at);
  }
  const std::size_t last = nblocks == 0 ? 0 : bytes.size() - (nblocks - 1) * block_size;
  put(nblocks);
  put(block_size);
  put(last == block_size ? 0 : last);
  for (std::uint64_t s : sizes) put(s);
  return e;
}

}  // namespace softdeca::vtk
