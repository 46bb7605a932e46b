// roft_relight — a photometric variant of a recorded EuRoC/ASL sequence: gain jumps as an
// auto-exposure camera makes them, or low light with sensor noise (roft/sim/exposure.hpp).
//
//   roft_relight --dataset IN --out OUT --variant jumps|ae|dark [--seed S] [--period S] [--levels a,b,..]
//                [--tau S] [--exposure E] [--electrons-per-dn K] [--read-noise DN]
//
// OUT is a copy of IN (every file but cam0's images is copied as it is: IMU, ground truth,
// calibration, data.csv) with each cam0 image replaced by its variant, the same file name. Variants
// (each setting can be overridden):
//   jumps  the gain steps every second through 1, 0.45, 1, 2.2 and holds (bench/tracker_eval's schedule)
//   ae     the gain jumps every second to 0.4 then 2.5, alternately, and the camera's auto exposure
//          brings it back to 1 with a time constant of 0.3 s
//   dark   a quarter of the light (exposure 0.25) with shot noise (1 electron per DN) and 2 DN of read
//          noise, seed 1: about 20 DN of mean signal on EuRoC's machine hall
// Exit status: 0 done, 1 failed (unreadable input, unwritable output), 2 bad usage.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "common/cli.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/exposure.hpp"

using namespace roft;
namespace fs = std::filesystem;

namespace {

const char* kUsage =
    "usage: roft_relight --dataset IN --out OUT --variant jumps|ae|dark [--seed S] [--period S]\n"
    "                    [--levels a,b,...] [--tau S] [--exposure E] [--electrons-per-dn K] [--read-noise DN]\n"
    "  --dataset IN        EuRoC/ASL sequence folder (IN/mav0/cam0, ...)\n"
    "  --out OUT           the variant's folder (must not exist or be empty)\n"
    "  --variant V         jumps: gain 1, 0.45, 1, 2.2 each for 1 s, held\n"
    "                      ae:    gain jumps to 0.4, then 2.5, each second, auto exposure recovers (tau 0.3 s)\n"
    "                      dark:  exposure 0.25, shot noise 1 e-/DN, read noise 2 DN\n"
    "  --period S          seconds between jumps (default 1)\n"
    "  --levels a,b,...    the gains of successive periods, cycled\n"
    "  --tau S             auto-exposure recovery time constant, s (0: hold the level)\n"
    "  --exposure E        light relative to the recording\n"
    "  --electrons-per-dn K, --read-noise DN   the sensor's noise (turns the noise on)\n"
    "  --seed S            noise seed (default 1)\n";

std::vector<double> parse_levels(const examples::Cli& cli, const std::string& v) {
  std::vector<double> out;
  std::stringstream ss(v);
  std::string item;
  while (std::getline(ss, item, ','))
    out.push_back(cli.number<double>("--levels", item, 1e-3, 1e3, "comma-separated gains in [0.001, 1000]"));
  if (out.empty()) cli.usage_error("--levels expects comma-separated gains, got '" + v + "'");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const examples::Cli cli("roft_relight", kUsage);
  std::string in, out, variant;
  sim::ExposureSchedule sched;
  sim::SensorNoise sensor;
  std::uint64_t seed = 1;
  // Overrides, applied after the variant's settings.
  std::vector<std::pair<std::string, std::string>> overrides;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--dataset") in = value();
    else if (s == "--out") out = value();
    else if (s == "--variant") variant = cli.choice<std::string>(s, value(), {{"jumps", "jumps"}, {"ae", "ae"}, {"dark", "dark"}});
    else if (s == "--seed") seed = static_cast<std::uint64_t>(cli.integer(s, value(), 0));
    else if (s == "--period" || s == "--levels" || s == "--tau" || s == "--exposure" || s == "--electrons-per-dn" ||
             s == "--read-noise")
      overrides.emplace_back(s, value());
    else cli.usage_error("unknown argument " + s);
  });
  if (in.empty() || out.empty() || variant.empty()) cli.usage_error("--dataset, --out and --variant are required");
  if (variant == "jumps") {
    sched.levels = {1.0, 0.45, 1.0, 2.2};
  } else if (variant == "ae") {
    sched.levels = {0.4, 2.5};
    sched.recover_tau_s = 0.3;
  } else {
    sensor.exposure = 0.25;
    sensor.noise = true;
    sensor.electrons_per_dn = 1.0;
    sensor.read_noise_dn = 2.0;
  }
  for (const auto& [opt, v] : overrides) {
    if (opt == "--period") sched.period_s = cli.number<double>(opt, v, 1e-3, 1e6, "seconds > 0");
    else if (opt == "--levels") sched.levels = parse_levels(cli, v);
    else if (opt == "--tau") sched.recover_tau_s = cli.number<double>(opt, v, 0.0, 1e6, "seconds >= 0");
    else if (opt == "--exposure") sensor.exposure = cli.number<double>(opt, v, 1e-3, 1e3, "a factor in [0.001, 1000]");
    else if (opt == "--electrons-per-dn")
      sensor.electrons_per_dn = cli.number<double>(opt, v, 1e-3, 1e6, "electrons per DN > 0"), sensor.noise = true;
    else sensor.read_noise_dn = cli.number<double>(opt, v, 0.0, 255.0, "DN in [0, 255]"), sensor.noise = true;
  }
  try {
    const io::EurocDataset ds = io::read_euroc(in);
    const fs::path src = fs::path(ds.root).parent_path(), dst(out);
    if (fs::exists(dst) && !fs::is_empty(dst)) throw Error(out + ": exists and is not empty (choose a new folder)");
    const auto& images = ds.cameras[0].images;
    const fs::path cam_data = fs::path(images.front().path).parent_path();
    fs::create_directories(dst);
    // Everything but cam0's images, as it is.
    for (auto it = fs::recursive_directory_iterator(src); it != fs::recursive_directory_iterator(); ++it) {
      const fs::path rel = fs::relative(it->path(), src);
      if (fs::equivalent(it->path(), cam_data)) {
        fs::create_directories(dst / rel);
        it.disable_recursion_pending();
        continue;
      }
      if (it->is_directory()) fs::create_directories(dst / rel);
      else fs::copy_file(it->path(), dst / rel, fs::copy_options::overwrite_existing);
    }
    const fs::path out_data = dst / fs::relative(cam_data, src);
    const std::int64_t t0 = images.front().t_ns;
    double mean_in = 0, mean_out = 0, gmin = 1e9, gmax = 0;
    for (std::size_t k = 0; k < images.size(); ++k) {
      const cv::Mat img = cv::imread(images[k].path, cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw Error(images[k].path + ": cannot read the image");
      const double g = sched.gain(1e-9 * static_cast<double>(images[k].t_ns - t0));
      gmin = std::min(gmin, g), gmax = std::max(gmax, g);
      const cv::Mat v = sim::relight(img, g, sensor, seed * 1'000'003ULL + k);
      const fs::path p = out_data / fs::path(images[k].path).filename();
      if (!cv::imwrite(p.string(), v)) throw Error(p.string() + ": cannot write the image");
      mean_in += cv::mean(img)[0], mean_out += cv::mean(v)[0];
    }
    const double n = static_cast<double>(images.size());
    std::printf("roft_relight: %s -> %s, variant %s: %zu images, gain %.3f..%.3f, exposure %.3f, noise %s; mean "
                "intensity %.1f -> %.1f DN\n",
                ds.root.c_str(), out.c_str(), variant.c_str(), images.size(), gmin, gmax, sensor.exposure,
                sensor.noise ? "on" : "off", mean_in / n, mean_out / n);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roft_relight: %s\n", e.what());
    return 1;
  }
  return 0;
}
