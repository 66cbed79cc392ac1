// OFF (ASCII; the COFF/NOFF/STOFF variants too, whose extra per-vertex values are skipped):
// counts are checked against the file size before reserving; faces are read line by line so
// that trailing colour values are ignored. Plus a writer.

#include <cmath>
#include <string>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

/// Splits into lines on '\n', skipping blank and '#' comment lines; '\r' counts as whitespace.
class LineReader {
  public:
    explicit LineReader(std::string_view text) : text_(text) {}
    bool next(std::string_view& line) {
        while (pos_ < text_.size()) {
            std::size_t eol = text_.find('\n', pos_);
            if (eol == std::string_view::npos) eol = text_.size();
            line = text_.substr(pos_, eol - pos_);
            pos_ = eol + 1;
            ++line_no_;
            const std::size_t hash = line.find('#');
            if (hash != std::string_view::npos) line = line.substr(0, hash);
            TokenScanner probe(line);
            if (!probe.at_end()) return true;
        }
        return false;
    }
    std::size_t line_no() const { return line_no_; }
    std::size_t remaining() const { return pos_ < text_.size() ? text_.size() - pos_ : 0; }

  private:
    std::string_view text_;
    std::size_t pos_ = 0;
    std::size_t line_no_ = 0;
};

}  // namespace

Result<MeshArrays> parse_off(std::string_view bytes, Report& report) {
    LineReader lines(bytes);
    std::string_view line;
    if (!lines.next(line)) return make_error(ErrorCode::InvalidInput, "empty OFF file");
    TokenScanner first(line);
    const std::string magic(first.next());
    if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
        return make_error(ErrorCode::InvalidInput,
                          "not an OFF file (first word '" + magic.substr(0, 32) + "')");
    if (magic.find('4') != std::string::npos || magic.find('n') != std::string::npos)
        return make_error(ErrorCode::Unsupported, "OFF variant '" + magic + "' is not supported");
    std::string_view rest = first.next();
    if (lower(rest) == "binary")
        return make_error(ErrorCode::Unsupported,
                          "binary OFF is not supported; convert it to ASCII OFF or PLY");
    // The counts may follow the magic on the same line.
    TokenScanner counts(rest.empty() ? std::string_view{} : line.substr(line.find(rest)));
    if (rest.empty()) {
        if (!lines.next(line))
            return make_error(ErrorCode::InvalidInput, "OFF file ends before the counts line");
        counts = TokenScanner(line);
    }
    long long nv = -1, nf = -1;
    if (!parse_int(counts.next(), nv) || !parse_int(counts.next(), nf) || nv < 0 || nf < 0)
        return make_error(ErrorCode::InvalidInput,
                          "line " + std::to_string(lines.line_no()) +
                              ": expected 'vertices faces [edges]' counts");
    // Each vertex line needs at least "0 0 0\n" (6 bytes), each face "3 0 1 2\n" (8 bytes).
    const double needed = 6.0 * static_cast<double>(nv) + 8.0 * static_cast<double>(nf);
    if (needed > static_cast<double>(lines.remaining()) + 1)
        return make_error(ErrorCode::InvalidInput, "header says " + std::to_string(nv) +
                                                       " vertices and " + std::to_string(nf) +
                                                       " faces, but the file has only " +
                                                       std::to_string(lines.remaining()) +
                                                       " bytes left (truncated or wrong counts?)");
    MeshArrays soup;
    soup.positions.reserve(static_cast<std::size_t>(nv));
    soup.triangles.reserve(static_cast<std::size_t>(nf));
    for (long long i = 0; i < nv; ++i) {
        if (!lines.next(line))
            return make_error(
                ErrorCode::InvalidInput,
                "file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
        TokenScanner words(line);
        Eigen::Vector3d p;
        for (int k = 0; k < 3; ++k) {
            const std::string_view t = words.next();
            if (!parse_double(t, p[k]))
                return make_error(ErrorCode::InvalidInput,
                                  "line " + std::to_string(lines.line_no()) + ": vertex " +
                                      std::to_string(i) + ": '" + std::string(t.substr(0, 32)) +
                                      "' is not a number");
        }
        if (!p.allFinite())
            return make_error(
                ErrorCode::InvalidInput,
                "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
        soup.positions.push_back(p);
    }
    
    PolygonSink polygon_sink{soup};
    std::vector<std::uint32_t> poly;
    for (long long f = 0; f < nf; ++f) {
        if (!lines.next(line))
            return make_error(ErrorCode::InvalidInput, "file ends after " + std::to_string(f) +
                                                           " of " + std::to_string(nf) +
                                                           " faces (wrong count?)");
        TokenScanner words(line);
        long long n = -1;
        if (!parse_int(words.next(), n) || n < 0 || n > 1'000'000)
            return make_error(ErrorCode::InvalidInput, "line " + std::to_string(lines.line_no()) +
                                                           ": face " + std::to_string(f) +
                                                           " has a bad vertex count");
        poly.clear();
        for (long long j = 0; j < n; ++j) {
            long long idx = -1;
            const std::string_view t = words.next();
            if (!parse_int(t, idx))
                return make_error(ErrorCode::InvalidInput,
                                  "line " + std::to_string(lines.line_no()) + ": face " +
                                      std::to_string(f) + " lists " + std::to_string(n) +
                                      " vertices but '" + std::string(t.substr(0, 32)) +
                                      "' is not an index");
            if (idx < 0 || idx >= nv)
                return make_error(ErrorCode::InvalidInput,
                                  "face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(idx) + " but there are only " +
                                      std::to_string(nv) + " vertices");
            poly.push_back(static_cast<std::uint32_t>(idx));
        }
        polygon_sink.add(poly);
    }
    polygon_sink.report_to(report);
    return soup;
}

std::string off_bytes(const MeshArrays& soup) {
    std::string out = "OFF\n# written by crownprep, units mm\n";
    out += std::to_string(soup.positions.size()) + " " + std::to_string(soup.triangles.size()) +
           " 0\n";
    append_text_body(out, soup, "", "3 ", 0);
    return out;
}

}  // namespace crownprep::geo::io_detail
