#include "geometry/volume/dicom_element_lengths.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gdcmDict.h>
#include <gdcmDictEntry.h>
#include <gdcmDicts.h>
#include <gdcmGlobal.h>
#include <gdcmTag.h>
#include <gdcmVR.h>
#include <zlib.h>

namespace crownprep::geo::detail {

namespace {

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;

enum class Syntax { ExplicitLittle, ImplicitLittle, ExplicitBig };

std::uint16_t u16(const unsigned char* p, bool big) {
    return big ? std::uint16_t(p[0] << 8 | p[1]) : std::uint16_t(p[1] << 8 | p[0]);
}
std::uint32_t u32(const unsigned char* p, bool big) {
    return big ? std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
                     p[3]
               : std::uint32_t(p[3]) << 24 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[1]) << 8 |
                     p[0];
}

bool is_vr(const unsigned char* p) {
    static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD",
                                       "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                                       "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                                       "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    for (const char* vr : kVrs)
        if (p[0] == vr[0] && p[1] == vr[1]) return true;
    return false;
}

/// VRs whose explicit header is 12 bytes (2 reserved bytes, then a 32-bit length).
bool long_vr(const unsigned char* p) {
    static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                        "SV", "UC", "UN", "UR", "UT", "UV"};
    for (const char* vr : kLong)
        if (p[0] == vr[0] && p[1] == vr[1]) return true;
    return false;
}

std::string tag_name(std::uint16_t g, std::uint16_t e) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "(%04X,%04X)", unsigned(g), unsigned(e));
    return buf;
}

/// Inflates the raw deflate stream from `offset` to the end of the file, up to 256 MiB.
Result<std::string> inflate_rest(std::ifstream& in, std::uint64_t offset, std::uint64_t file_size) {
    constexpr std::size_t kMaxInflated = std::size_t{256} << 20;
    z_stream z{};
    if (inflateInit2(&z, -15) != Z_OK)
        return make_error(ErrorCode::Internal, "zlib: inflateInit2 failed");
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    std::string out;
    std::vector<unsigned char> chunk(std::size_t{1} << 16);
    std::vector<unsigned char> buf(std::size_t{1} << 16);
    int rc = Z_OK;
    std::uint64_t left = file_size - std::min(file_size, offset);
    while (rc == Z_OK) {
        if (z.avail_in == 0) {
            if (left == 0) break;
            in.read(reinterpret_cast<char*>(chunk.data()),
                    static_cast<std::streamsize>(std::min<std::uint64_t>(chunk.size(), left)));
            const auto got = static_cast<uInt>(in.gcount());
            if (got == 0) break;
            left -= got;
            z.next_in = chunk.data();
            z.avail_in = got;
        }
        z.next_out = buf.data();
        z.avail_out = static_cast<uInt>(buf.size());
        rc = inflate(&z, Z_NO_FLUSH);
        out.append(reinterpret_cast<const char*>(buf.data()), buf.size() - z.avail_out);
        if (out.size() > kMaxInflated) {
            inflateEnd(&z);
            return make_error(ErrorCode::InvalidInput,
                              "the deflated data set inflates to more than 256 MiB (limit)");
        }
        if (rc == Z_BUF_ERROR && z.avail_in == 0) rc = Z_OK;
    }
    inflateEnd(&z);
    if (rc != Z_OK && rc != Z_STREAM_END)
        return make_error(ErrorCode::InvalidInput, "the deflated data set is corrupt (zlib error " +
                                                       std::to_string(rc) + ")");
    return out;
}

}  // namespace

Result<void> check_dicom_element_lengths(const std::filesystem::path& file,
                                         bool through_pixel_data) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return make_error(ErrorCode::Io, file.string() + ": cannot open");
    in.seekg(0, std::ios::end);
    const auto file_size = static_cast<std::uint64_t>(in.tellg());
    // The bytes walked: the file, or (after a deflated transfer syntax's meta) the inflated data
    // set.
    std::uint64_t size = file_size;
    std::string inflated;
    bool from_inflated = false;
    auto read_at = [&](std::uint64_t pos, unsigned char* out, std::size_t n) {
        if (pos + n > size) return false;
        if (from_inflated) {
            std::memcpy(out, inflated.data() + pos, n);
            return true;
        }
        in.clear();
        in.seekg(static_cast<std::streamoff>(pos));
        in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
        return static_cast<std::size_t>(in.gcount()) == n;
    };

    std::uint64_t pos = 0;
    unsigned char h[132];
    if (read_at(0, h, 132) && std::memcmp(h + 128, "DICM", 4) == 0) pos = 132;
    if (!read_at(pos, h, 8))  // GDCM asserts on a file that ends right after the preamble
        return make_error(ErrorCode::InvalidInput, "too short to hold a DICOM element (" +
                                                       std::to_string(file_size) + " bytes)");
    // The file meta (group 0002) is explicit VR little endian; without it, guess like GDCM does.
    bool meta = u16(h, false) == 0x0002;
    // Part 10: the file meta follows "DICM". GDCM guesses another encoding otherwise (and reads
    // lengths this walk would not see).
    if (pos == 132 && !meta)
        return make_error(ErrorCode::InvalidInput,
                          "no file meta information (group 0002) after the DICM preamble (corrupt "
                          "file)");
    const std::uint64_t meta_start = pos;
    std::optional<std::uint32_t> meta_length;  // (0002,0000), when the file has it
    Syntax syntax = Syntax::ExplicitLittle;
    if (!meta) {
        const bool swapped = u16(h, false) > 0x00FF && u16(h, true) <= 0x00FF;
        syntax = !is_vr(h + 4) ? Syntax::ImplicitLittle
                 : swapped     ? Syntax::ExplicitBig
                               : Syntax::ExplicitLittle;
    }
    std::string transfer_syntax;
    // The open sequences, items and encapsulated pixel data, innermost last, each with the byte
    // where it ends (kOpenEnded: at its delimiter) and the encoding inside it (an explicit-VR
    // UN sequence holds implicit-VR items).
    enum class Kind { Sequence, Item, Fragments };
    struct Open {
        Kind kind;
        std::uint64_t end;
        Syntax syntax;
    };
    constexpr std::uint64_t kOpenEnded = ~std::uint64_t{0};
    std::vector<Open> open;
    auto corrupt = [&](const std::string& why) {
        return make_error(ErrorCode::InvalidInput, why + " (corrupt file)");
    };
    // An explicit-VR header without a valid VR: GDCM would guess on (and allocate whatever the
    // guess reads as a length), so the file is refused here.
    auto lost = [&](std::uint64_t at) {
        return corrupt("no valid DICOM element header at byte " + std::to_string(at));
    };
    // Closes the containers that end at `pos`; one that `pos` went past was overrun.
    auto close_ended = [&]() -> Result<void> {
        while (!open.empty() && open.back().end != kOpenEnded && pos >= open.back().end) {
            if (pos > open.back().end)
                return corrupt("an element at byte " + std::to_string(pos) +
                               " runs past the end of its sequence or item (byte " +
                               std::to_string(open.back().end) + ")");
            open.pop_back();
        }
        return {};
    };
    while (pos + 8 <= size) {
        if (auto ok = close_ended(); !ok) return ok;
        if (!read_at(pos, h, 8)) return lost(pos);
        const bool in_meta = meta && u16(h, false) == 0x0002;
        if (meta && !in_meta) {
            meta = false;
            while (!transfer_syntax.empty() &&
                   (transfer_syntax.back() == '\0' || transfer_syntax.back() == ' '))
                transfer_syntax.pop_back();
            if (transfer_syntax == "1.2.840.10008.1.2")
                syntax = Syntax::ImplicitLittle;
            else if (transfer_syntax == "1.2.840.10008.1.2.2")
                syntax = Syntax::ExplicitBig;
            else
                syntax = Syntax::ExplicitLittle;
            // GDCM trusts the group length to find the data set; a wrong one sends it down a
            // recovery path that asserts.
            if (meta_length && meta_start + 12 + *meta_length != pos)
                return corrupt("file meta group length (0002,0000) says " +
                               std::to_string(*meta_length) + " bytes, its elements take " +
                               std::to_string(pos - meta_start - 12));
            if (transfer_syntax == "1.2.840.10008.1.2.1.99") {
                // Deflated: the rest is a raw deflate stream of an explicit VR little endian
                // data set; inflate it (GDCM would hold it whole too) and walk that.
                auto data = inflate_rest(in, pos, file_size);
                if (!data) return data.error();
                inflated = std::move(*data);
                from_inflated = true;
                size = inflated.size();
                pos = 0;
                continue;
            }
        }
        const Syntax s = in_meta || open.empty() ? (in_meta ? Syntax::ExplicitLittle : syntax)
                                                 : open.back().syntax;
        const bool big = s == Syntax::ExplicitBig;
        const std::uint16_t group = u16(h, big), element = u16(h + 2, big);
        const Kind* inside = open.empty() ? nullptr : &open.back().kind;
        if (group == 0xFFFE) {  // item, item delimiter, sequence delimiter: tag + 32-bit length
            const std::uint32_t len = u32(h + 4, big);
            const std::uint64_t at = pos;
            pos += 8;
            const std::uint64_t left = size - pos;
            const bool open_ended = !open.empty() && open.back().end == kOpenEnded;
            // Delimiters carry no value; GDCM allocates whatever length one claims.
            if ((element == 0xE00D || element == 0xE0DD) && len != 0)
                return corrupt("a delimiter at byte " + std::to_string(at) + " claims " +
                               std::to_string(len) + " bytes (it has none)");
            if (element == 0xE000) {
                if (!inside || *inside == Kind::Item)
                    return corrupt("an item at byte " + std::to_string(at) +
                                   " is not inside a sequence");
                if (len != kUndefined && len > left)
                    return corrupt("item at byte " + std::to_string(at) + " claims " +
                                   std::to_string(len) + " bytes; " + std::to_string(left) +
                                   " are left");
                if (*inside == Kind::Fragments) {
                    if (len == kUndefined)
                        return corrupt("pixel data fragment at byte " + std::to_string(at) +
                                       " has no length");
                    pos += len;  // a fragment's compressed bytes
                } else {
                    open.push_back({Kind::Item, len == kUndefined ? kOpenEnded : pos + len, s});
                }
            } else if (element == 0xE00D) {
                if (!inside || *inside != Kind::Item || !open_ended)
                    return corrupt("an item delimiter at byte " + std::to_string(at) +
                                   " closes no open item");
                open.pop_back();
            } else if (element == 0xE0DD) {
                if (!inside || *inside == Kind::Item || !open_ended)
                    return corrupt("a sequence delimiter at byte " + std::to_string(at) +
                                   " closes no open sequence");
                open.pop_back();
            } else {
                return corrupt("unknown item tag (FFFE," + tag_name(group, element).substr(6, 4) +
                               ") at byte " + std::to_string(at));
            }
            continue;
        }
        // Zero bytes are no element: a file of zeros would otherwise walk as billions of empty
        // (0000,0000) elements.
        if (group == 0 && element == 0 && u32(h + 4, false) == 0)
            return corrupt("zero bytes at byte " + std::to_string(pos) +
                           " where an element should be");
        if (inside && *inside != Kind::Item)
            return corrupt("element " + tag_name(group, element) + " at byte " +
                           std::to_string(pos) + " stands in a sequence, where only items may");
        std::uint64_t header = 8;
        std::uint32_t len = 0;
        bool sequence = false;
        if (s == Syntax::ImplicitLittle) {
            len = u32(h + 4, false);
        } else {
            if (!is_vr(h + 4)) return lost(pos);
            if (long_vr(h + 4)) {
                unsigned char l[4];
                if (!read_at(pos + 8, l, 4)) return lost(pos);
                len = u32(l, big);
                header = 12;
            } else {
                len = u16(h + 6, big);
            }
            sequence = h[4] == 'S' && h[5] == 'Q';
        }
        // GDCM's header scan stops at the top-level pixel data (an icon's is nested).
        const bool pixel_data = group == 0x7FE0 && element == 0x0010;
        if (pixel_data && open.empty() && !through_pixel_data) return {};
        pos += header;
        const std::uint64_t left = size - std::min(size, pos);
        if (len == kUndefined) {  // a sequence or encapsulated pixel data: walk into it
            const bool un = s != Syntax::ImplicitLittle && h[4] == 'U' && h[5] == 'N';
            open.push_back({pixel_data ? Kind::Fragments : Kind::Sequence, kOpenEnded,
                            un ? Syntax::ImplicitLittle : s});
            continue;
        }
        if (len > left) {
            if (pixel_data)
                return make_error(ErrorCode::InvalidInput,
                                  "the file ends " + std::to_string(len - left) +
                                      " bytes before the end of its pixel data (truncated file?)");
            return make_error(ErrorCode::InvalidInput,
                              "element " + tag_name(group, element) + " at byte " +
                                  std::to_string(pos - header) + " claims " + std::to_string(len) +
                                  " bytes; " + std::to_string(left) +
                                  " are left (corrupt or truncated file)");
        }
        // GDCM's readers take the geometry and pixel attributes (groups 0018, 0020, 0028) with
        // gdcm::Attribute, which asserts that the file's VR is compatible with the standard's.
        if (open.empty() && s != Syntax::ImplicitLittle &&
            (group == 0x0018 || group == 0x0020 || group == 0x0028)) {
            const char vr_text[3] = {char(h[4]), char(h[5]), '\0'};
            const gdcm::VR file_vr(gdcm::VR::GetVRTypeFromFile(vr_text));
            const gdcm::VR dict_vr = gdcm::Global::GetInstance()
                                         .GetDicts()
                                         .GetPublicDict()
                                         .GetDictEntry(gdcm::Tag(group, element))
                                         .GetVR();
            if (dict_vr != gdcm::VR::INVALID && dict_vr != gdcm::VR::UN &&
                file_vr != gdcm::VR::UN && !dict_vr.Compatible(file_vr))
                return corrupt("element " + tag_name(group, element) + " at byte " +
                               std::to_string(pos - header) + " has VR " + vr_text +
                               ", the standard says " + gdcm::VR::GetVRString(dict_vr));
        }
        // GDCM's pixmap reader asserts that the image pixel module's counts are US values (2
        // bytes) and that there are at most 4 samples per pixel.
        if (open.empty() && group == 0x0028 &&
            (element == 0x0002 || element == 0x0010 || element == 0x0011 ||
             (element >= 0x0100 && element <= 0x0103))) {
            const bool us_vr = s == Syntax::ImplicitLittle || (h[4] == 'U' && h[5] == 'S') ||
                               (h[4] == 'S' && h[5] == 'S');
            unsigned char v[2] = {0, 0};
            if (!us_vr || len != 2 || !read_at(pos, v, 2))
                return corrupt("element " + tag_name(group, element) + " at byte " +
                               std::to_string(pos - header) + " is not one US value");
            if (element == 0x0002 && (u16(v, big) == 0 || u16(v, big) > 4))
                return corrupt("Samples per Pixel (0028,0002) is " + std::to_string(u16(v, big)) +
                               " (1 to 4)");
        }
        // GDCM's pixmap reader asserts that a Recognition Code (0008,0010), retired since
        // ACR-NEMA, names ACR-NEMA or MIPS.
        if (open.empty() && group == 0x0008 && element == 0x0010) {
            std::string code(std::min<std::size_t>(len, 16), '\0');
            if (!read_at(pos, reinterpret_cast<unsigned char*>(code.data()), code.size()))
                return lost(pos);
            if (code.rfind("ACR-NEMA", 0) != 0 && code.rfind("ACRNEMA", 0) != 0 &&
                code.rfind("MIPS 2.0", 0) != 0)
                return corrupt("Recognition Code (0008,0010) at byte " +
                               std::to_string(pos - header) +
                               " is not 'ACR-NEMA' (GDCM cannot read the file)");
        }
        if (in_meta && element == 0x0000 && len == 4) {
            unsigned char v[4];
            if (!read_at(pos, v, 4)) return lost(pos);
            meta_length = u32(v, false);
        }
        if (in_meta && element == 0x0010) {
            transfer_syntax.assign(std::min<std::size_t>(len, 64), '\0');
            if (!read_at(pos, reinterpret_cast<unsigned char*>(transfer_syntax.data()),
                         transfer_syntax.size()))
                return lost(pos);
        }
        // Implicit VR does not say which elements are sequences: one whose value starts with an
        // item tag is walked into, so the lengths nested in it are checked too.
        if (!sequence && s == Syntax::ImplicitLittle && len >= 8) {
            unsigned char t[4];
            sequence = read_at(pos, t, 4) && u16(t, false) == 0xFFFE && u16(t + 2, false) == 0xE000;
        }
        if (sequence)
            open.push_back({Kind::Sequence, pos + len, s});
        else
            pos += len;
    }
    if (auto ok = close_ended(); !ok) return ok;
    // GDCM asserts on a file that ends inside its file meta (no data set after it).
    if (meta) return corrupt("the file ends inside its file meta information (group 0002)");
    // A partial element header at the end: GDCM's recovery for it asserts (aborts the process).
    if (pos < size)
        return corrupt(std::to_string(size - pos) +
                       " bytes after the last element are too few for an element header");
    // So does a file that ends inside a sequence or item (GDCM expects its delimiter).
    if (!open.empty() && open.front().kind == Kind::Fragments)
        return make_error(ErrorCode::InvalidInput,
                          "the file ends inside its encapsulated pixel data (truncated file?)");
    if (!open.empty()) return corrupt("the file ends inside a sequence or item");
    return {};
}

}  // namespace crownprep::geo::detail
