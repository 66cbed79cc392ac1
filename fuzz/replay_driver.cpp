// The main() a harness gets in the normal (gcc) build, where libFuzzer is not available: replays
// the seed corpus, then mutates it at random for a fixed time (bit flips, interesting bytes,
// large numbers written into what may be header fields, numbers typed into text, truncation,
// chunk deletion and duplication, splicing two seeds). Deterministic for a given --seed (the time
// limit only decides how many inputs run). Not coverage-guided: CI's short run of each harness,
// and a way to replay one crashing file without clang.
//
//   HARNESS [--seconds S] [--seed N] [--max-len BYTES] [--max-seeds K] [--timeout S] PATH...
//
// A PATH is a file or a folder (read recursively, in sorted order; at most K files per folder, of
// at most BYTES each; missing paths are skipped with a note). On a crash, abort, uncaught
// exception or an input running longer than --timeout seconds, the input is written to
// ./crash-<harness>-<n> and the process dies with the signal; a sanitizer build reports first.

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

// The input being run, for the signal handlers (written with write(2) only).
const std::uint8_t* g_data = nullptr;
std::size_t g_size = 0;
char g_crash_path[512] = "crash-input";

void dump_input_and_die(int sig) {
    const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
        std::size_t done = 0;
        while (g_data && done < g_size) {
            const ssize_t w = ::write(fd, g_data + done, g_size - done);
            if (w <= 0) break;
            done += static_cast<std::size_t>(w);
        }
        ::close(fd);
    }
    static const char msg1[] = "\nreplay_driver: the input that failed is in ";
    (void)!::write(2, msg1, sizeof msg1 - 1);
    (void)!::write(2, g_crash_path, std::strlen(g_crash_path));
    static const char msg2[] = " (replay: HARNESS that-file)\n";
    (void)!::write(2, msg2, sizeof msg2 - 1);
    ::signal(sig, SIG_DFL);
    ::raise(sig);
}

void on_alarm(int) {
    static const char msg[] = "\nreplay_driver: input ran past --timeout (hang)\n";
    (void)!::write(2, msg, sizeof msg - 1);
    dump_input_and_die(SIGABRT);
}

void run_one(const Bytes& input, unsigned timeout_s) {
    // Give the harness its own heap copy, so an over-read past the end is caught by ASan.
    Bytes copy(input);
    g_data = copy.data();
    g_size = copy.size();
    ::alarm(timeout_s);
    LLVMFuzzerTestOneInput(copy.data(), copy.size());
    ::alarm(0);
}

Bytes read_file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Options {
    double seconds = 0;
    std::uint64_t seed = 1;
    std::size_t max_len = 1 << 20;
    std::size_t max_seeds = 200;
    unsigned timeout_s = 20;
    std::vector<fs::path> paths;
};

void load_seeds(const fs::path& p, const Options& o, std::vector<Bytes>& seeds) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) {
        seeds.push_back(read_file(p));
        return;
    }
    if (!fs::is_directory(p, ec)) {
        std::fprintf(stderr, "replay_driver: %s is absent, skipped\n", p.string().c_str());
        return;
    }
    std::vector<fs::path> files;
    for (auto it =
             fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
        if (it->is_regular_file(ec) && it->file_size(ec) <= o.max_len) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    if (files.size() > o.max_seeds) {
        // An even spread over the sorted list, not the first K (they would all be one kind).
        std::vector<fs::path> picked;
        for (std::size_t i = 0; i < o.max_seeds; ++i)
            picked.push_back(files[i * files.size() / o.max_seeds]);
        files.swap(picked);
    }
    for (const auto& f : files) seeds.push_back(read_file(f));
}

/// Values that break size and count fields: around the powers of two and the int limits.
constexpr std::uint64_t kInteresting[] = {0,
                                          1,
                                          2,
                                          3,
                                          7,
                                          8,
                                          16,
                                          255,
                                          256,
                                          348,
                                          4095,
                                          4096,
                                          32767,
                                          32768,
                                          65535,
                                          65536,
                                          0x7fffffff,
                                          0x80000000,
                                          0xffffffff,
                                          0x100000000ull,
                                          0x7fffffffffffffffull,
                                          0xffffffffffffffffull};
const char* const kTextNumbers[] = {
    "0",   "-1",  "4294967295", "2147483648",           "65535",  "1e308",
    "nan", "inf", "-0",         "99999999999999999999", "1e-320", "3"};

class Mutator {
  public:
    Mutator(std::uint64_t seed, std::size_t max_len) : rng_(seed), max_len_(max_len) {}

    Bytes mutate(const std::vector<Bytes>& seeds) {
        Bytes b = seeds[pick(seeds.size())];
        const int ops = 1 + static_cast<int>(pick(4));
        for (int i = 0; i < ops; ++i) one(b, seeds);
        if (b.size() > max_len_) b.resize(max_len_);
        return b;
    }

  private:
    std::size_t pick(std::size_t n) {
        return n ? std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_) : 0;
    }

    // A position biased towards the start of the file, where headers are.
    std::size_t where(std::size_t size) {
        if (!size) return 0;
        return pick(2) ? pick(std::min<std::size_t>(size, 512)) : pick(size);
    }

    void one(Bytes& b, const std::vector<Bytes>& seeds) {
        switch (pick(9)) {
            case 0:  // bit flip
                if (!b.empty()) b[where(b.size())] ^= static_cast<std::uint8_t>(1u << pick(8));
                break;
            case 1: {  // interesting byte
                static constexpr std::uint8_t v[] = {0, 1, 0x7f, 0x80, 0xff, '\n', ' ', '-', '9'};
                if (!b.empty()) b[where(b.size())] = v[pick(sizeof v)];
                break;
            }
            case 2: {  // a large number over 2, 4 or 8 bytes, either byte order
                if (b.empty()) break;
                const std::uint64_t v = kInteresting[pick(std::size(kInteresting))];
                const std::size_t width = std::size_t{2} << pick(3);
                const std::size_t at = where(b.size());
                const bool big = pick(2);
                for (std::size_t k = 0; k < width && at + k < b.size(); ++k)
                    b[at + k] = static_cast<std::uint8_t>(v >> (8 * (big ? width - 1 - k : k)));
                break;
            }
            case 3: {  // a number typed over a digit run of a text format
                if (b.empty()) break;
                std::size_t at = where(b.size());
                while (at < b.size() && !(b[at] >= '0' && b[at] <= '9')) ++at;
                std::size_t end = at;
                while (end < b.size() && ((b[end] >= '0' && b[end] <= '9') || b[end] == '.' ||
                                          b[end] == 'e' || b[end] == '-'))
                    ++end;
                const std::string s = kTextNumbers[pick(std::size(kTextNumbers))];
                b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
                        b.begin() + static_cast<std::ptrdiff_t>(end));
                b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), s.begin(), s.end());
                break;
            }
            case 4:  // truncation
                if (!b.empty()) b.resize(pick(b.size()));
                break;
            case 5: {  // delete a chunk
                if (b.empty()) break;
                const std::size_t at = pick(b.size()),
                                  n = 1 + pick(std::min<std::size_t>(64, b.size() - at));
                b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
                        b.begin() + static_cast<std::ptrdiff_t>(at + n));
                break;
            }
            case 6: {  // duplicate a chunk in place
                if (b.empty() || b.size() > max_len_ / 2) break;
                const std::size_t at = pick(b.size()),
                                  n = 1 + pick(std::min<std::size_t>(256, b.size() - at));
                const Bytes chunk(b.begin() + static_cast<std::ptrdiff_t>(at),
                                  b.begin() + static_cast<std::ptrdiff_t>(at + n));
                b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), chunk.begin(), chunk.end());
                break;
            }
            case 7: {  // splice: the head of this input, the tail of another
                const Bytes& other = seeds[pick(seeds.size())];
                const std::size_t cut = pick(b.size() + 1), from = pick(other.size() + 1);
                b.resize(cut);
                b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
                break;
            }
            default: {  // random bytes at a random place
                const std::size_t at = pick(b.size() + 1), n = 1 + pick(8);
                Bytes r(n);
                for (auto& c : r) c = static_cast<std::uint8_t>(pick(256));
                b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), r.begin(), r.end());
                break;
            }
        }
    }

    std::mt19937_64 rng_;
    std::size_t max_len_;
};

int usage() {
    std::fprintf(stderr,
                 "usage: HARNESS [--seconds S] [--seed N] [--max-len BYTES] [--max-seeds K] "
                 "[--timeout S] PATH...\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
        if (a == "--seconds" || a == "--seed" || a == "--max-len" || a == "--max-seeds" ||
            a == "--timeout") {
            const char* v = value();
            if (!v) return usage();
            if (a == "--seconds") o.seconds = std::atof(v);
            if (a == "--seed") o.seed = std::strtoull(v, nullptr, 10);
            if (a == "--max-len") o.max_len = std::strtoull(v, nullptr, 10);
            if (a == "--max-seeds") o.max_seeds = std::strtoull(v, nullptr, 10);
            if (a == "--timeout") o.timeout_s = static_cast<unsigned>(std::atoi(v));
        } else if (a.rfind("--", 0) == 0) {
            return usage();
        } else {
            o.paths.emplace_back(a);
        }
    }
    const std::string name = fs::path(argv[0]).filename().string();
    std::snprintf(g_crash_path, sizeof g_crash_path, "crash-%s-seed%llu", name.c_str(),
                  static_cast<unsigned long long>(o.seed));
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(sig, dump_input_and_die);
    ::signal(SIGALRM, on_alarm);
    std::set_terminate([] {
        static const char msg[] = "\nreplay_driver: uncaught exception\n";
        (void)!::write(2, msg, sizeof msg - 1);
        std::abort();
    });

    std::vector<Bytes> seeds;
    for (const auto& p : o.paths) load_seeds(p, o, seeds);
    if (seeds.empty()) seeds.emplace_back();  // the empty input is a seed too

    const auto start = std::chrono::steady_clock::now();
    for (const auto& s : seeds) run_one(s, o.timeout_s);
    const double replay_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    Mutator mutator(o.seed, o.max_len);
    std::uint64_t mutated = 0;
    const auto deadline = start + std::chrono::duration<double>(o.seconds);
    while (std::chrono::steady_clock::now() < deadline) {
        run_one(mutator.mutate(seeds), o.timeout_s);
        ++mutated;
    }
    const double total_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "%s: %zu seeds replayed in %.2f s, %llu mutated inputs, %.1f s in all, no failure\n",
        name.c_str(), seeds.size(), replay_s, static_cast<unsigned long long>(mutated), total_s);
    return 0;
}
