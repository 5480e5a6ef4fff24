#pragma once
// VTK XML files (.vtu) as ParaView, VTK and meshio write them: a small XML scanner and the
// DataArray decoder for every encoding VTK writes (ascii; base64 inline "binary"; appended raw
// or base64), with header_type UInt32/UInt64 and the zlib or LZMA compressors.
//
// Binary payload layout (VTK "vtkXMLDataElement" conventions, UInt = header_type):
//   uncompressed:  UInt nbytes | nbytes of data
//   compressed:    UInt nblocks | UInt block_size | UInt last_block_size | UInt csize[nblocks]
//                  | the nblocks compressed blocks, one after the other
// Every block inflates to block_size bytes except the last, which inflates to last_block_size
// (0 there means a full block). Inline binary is base64 of the header followed by base64 of the
// data, each padded on its own (VTK) or one base64 run of both (meshio, uncompressed).
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace softdeca::vtk {

/// One XML element: tag name, attributes, the text directly inside it (children's text not
/// included) and its child elements.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;
  std::vector<XmlElement> children;

  const std::string* attribute(const std::string& key) const;
  /// First child with this tag name, or nullptr.
  const XmlElement* child(const std::string& tag) const;
};

/// A parsed VTK XML file. appended() is the bytes after the '_' of <AppendedData> up to the
/// end of the file (raw) or the base64 text up to the first character that is not base64.
struct VtkXmlFile {
  std::string file;  ///< path, for error messages
  XmlElement root;   ///< the <VTKFile> element
  bool has_appended = false;
  std::string appended_encoding;  ///< "raw" or "base64"
  std::size_t appended_begin = 0, appended_size = 0;  ///< where appended() lies in `bytes`
  std::string bytes;                                  ///< the whole file
  std::string_view appended() const { return std::string_view(bytes).substr(appended_begin, appended_size); }
  bool big_endian = false;
  int header_bytes = 4;     ///< 4 (UInt32) or 8 (UInt64)
  std::string compressor;   ///< "" or vtkZLibDataCompressor / vtkLZMADataCompressor
};

/// Reads and scans `path`. The `<?xml` line is optional. Throws InputError(file, element,
/// "expected ...") on malformed XML, a root other than VTKFile, unknown byte_order,
/// header_type or compressor.
VtkXmlFile read_vtk_xml(const std::string& path);

/// Decodes base64 text (whitespace ignored; '=' padding may end any 4-character group, so
/// separately padded runs decode to their concatenation). Throws InputError(file, field, ...)
/// on a character outside the alphabet or a run whose length is not a multiple of 4.
std::vector<std::uint8_t> decode_base64(std::string_view text, const std::string& file,
                                        const std::string& field);

/// The values of one <DataArray> as doubles (exact for every integer up to 2^53) or as 64-bit
/// integers (integer types only). Size = number of tuples x NumberOfComponents, read from the
/// data itself; callers check it against the counts they expect. `field` names the array in
/// errors (truncated data, bad base64, failed decompression, sizes that disagree).
std::vector<double> read_reals(const VtkXmlFile& vtk, const XmlElement& array, const std::string& field);
std::vector<std::int64_t> read_integers(const VtkXmlFile& vtk, const XmlElement& array,
                                        const std::string& field);

/// The NumberOfComponents attribute (1 when absent).
int components_of(const VtkXmlFile& vtk, const XmlElement& array, const std::string& field);

/// Writer side: one array's header and data bytes laid out as above. `compressor` is "" (none),
/// "vtkZLibDataCompressor" or "vtkLZMADataCompressor"; blocks hold `block_size` bytes.
struct EncodedArray {
  std::vector<std::uint8_t> header;
  std::vector<std::uint8_t> data;
};
EncodedArray encode_array(const std::vector<std::uint8_t>& bytes, int header_bytes,
                          const std::string& compressor, std::size_t block_size = 32768);

/// Standard padded base64 of n bytes.
std::string encode_base64(const std::uint8_t* p, std::size_t n);

}  // namespace softdeca::vtk
