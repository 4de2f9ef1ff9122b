// Device enumeration and the --device spellings. Every OpenCL call here is guarded: a machine
// without an ICD (ocl-icd then answers CL_PLATFORM_NOT_FOUND_KHR) has simply no devices.
#include "sdmvs/cl/devices.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

#include "cl/context.h"
#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

constexpr double kMiB = 1024.0 * 1024.0;

// Some drivers include the terminating NUL or trailing blanks in info strings.
std::string Clean(std::string text) {
  while (!text.empty() && (text.back() == '\0' || std::isspace(static_cast<unsigned char>(text.back())))) {
    text.pop_back();
  }
  return text;
}

std::vector<cl::Platform> Platforms() {
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error&) {
    platforms.clear();
  }
  return platforms;
}

std::vector<cl::Device> DevicesOf(const cl::Platform& platform) {
  std::vector<cl::Device> devices;
  try {
    platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
  } catch (const cl::Error&) {
    devices.clear();  // CL_DEVICE_NOT_FOUND: a platform without devices
  }
  return devices;
}

std::string TypeName(cl_device_type type) {
  if (type & CL_DEVICE_TYPE_GPU) return "gpu";
  if (type & CL_DEVICE_TYPE_CPU) return "cpu";
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

DeviceInfo Describe(const cl::Platform& platform, const cl::Device& device, int platform_index,
                    int device_index) {
  DeviceInfo info;
  info.platform_index = platform_index;
  info.device_index = device_index;
  info.platform = Clean(platform.getInfo<CL_PLATFORM_NAME>());
  info.name = Clean(device.getInfo<CL_DEVICE_NAME>());
  info.vendor = Clean(device.getInfo<CL_DEVICE_VENDOR>());
  info.type = TypeName(device.getInfo<CL_DEVICE_TYPE>());
  info.device_version = Clean(device.getInfo<CL_DEVICE_VERSION>());
  info.driver_version = Clean(device.getInfo<CL_DRIVER_VERSION>());
  info.opencl_c_version = Clean(device.getInfo<CL_DEVICE_OPENCL_C_VERSION>());
  info.global_memory = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
  info.max_allocation = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
  info.local_memory = device.getInfo<CL_DEVICE_LOCAL_MEM_SIZE>();
  info.compute_units = static_cast<int>(device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
  info.max_work_group_size = device.getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
  return info;
}

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// "<p>:<d>" with both parts plain decimal numbers.
bool ParseIndices(const std::string& spec, int* platform, int* device) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) return false;
  const std::string a = spec.substr(0, colon), b = spec.substr(colon + 1);
  for (const std::string* part : {&a, &b}) {
    if (part->size() > 6) return false;
    for (char c : *part) {
      if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    }
  }
  *platform = std::stoi(a);
  *device = std::stoi(b);
  return true;
}

std::string FoundList(const std::vector<DeviceInfo>& devices) {
  std::string text = "found ";
  for (size_t i = 0; i < devices.size(); ++i) {
    if (i > 0) text += ", ";
    text += devices[i].Id() + " " + devices[i].name + " (" + devices[i].type + ")";
  }
  return text;
}

// The ICD loader's search path decides which drivers are seen; name it when it was moved.
std::string NoPlatformMessage() {
  std::string message =
      "no OpenCL platform found: install an OpenCL driver (e.g. apt-get install pocl-opencl-icd)";
  for (const char* name : {"OCL_ICD_VENDORS", "OPENCL_VENDOR_PATH"}) {
    const char* value = std::getenv(name);
    if (value != nullptr && *value != '\0') {
      message += "; note " + std::string(name) + "='" + value + "' tells the ICD loader where to look";
    }
  }
  if (std::getenv("OCL_ICD_VENDORS") == nullptr) message += " (drivers are listed in /etc/OpenCL/vendors)";
  return message;
}

}  // namespace

std::string DeviceInfo::Id() const {
  return std::to_string(platform_index) + ":" + std::to_string(device_index);
}

std::string DeviceInfo::Describe() const {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(0);
  out << Id() << "  " << name << " (" << type << ", " << platform << ")  " << global_memory / kMiB
      << " MiB global, max allocation " << max_allocation / kMiB << " MiB, " << compute_units
      << " compute units, " << opencl_c_version << ", driver " << driver_version;
  return out.str();
}

std::vector<DeviceInfo> ListDevices() {
  std::vector<DeviceInfo> result;
  const std::vector<cl::Platform> platforms = Platforms();
  for (size_t p = 0; p < platforms.size(); ++p) {
    const std::vector<cl::Device> devices = DevicesOf(platforms[p]);
    for (size_t d = 0; d < devices.size(); ++d) {
      try {
        result.push_back(Describe(platforms[p], devices[d], static_cast<int>(p), static_cast<int>(d)));
      } catch (const cl::Error&) {
        // A device that cannot even answer info queries is unusable; leave it out.
      }
    }
  }
  return result;
}

DeviceInfo SelectDevice(const std::string& spec) {
  const std::vector<DeviceInfo> devices = ListDevices();
  if (devices.empty()) throw Error(NoPlatformMessage());
  const std::string choice = Lower(spec);
  const std::string advice =
      FoundList(devices) + ". Use auto, cpu, gpu or <platform>:<device> (see `sdmvs devices`)";
  const auto first_of_type = [&](const std::string& type) -> const DeviceInfo* {
    for (const DeviceInfo& device : devices) {
      if (device.type == type) return &device;
    }
    return nullptr;
  };
  if (choice == "auto" || choice.empty()) {
    const DeviceInfo* gpu = first_of_type("gpu");
    return gpu ? *gpu : devices.front();
  }
  if (choice == "cpu" || choice == "gpu") {
    const DeviceInfo* device = first_of_type(choice);
    if (device) return *device;
    throw Error("--device " + spec + ": no " + (choice == "gpu" ? "GPU" : "CPU") +
                " OpenCL device; " + advice);
  }
  // "gpu:1", "cpu:0": the n-th device of that type over all platforms (the spelling a
  // --device list for one rank per GPU uses).
  for (const std::string type : {"gpu", "cpu"}) {
    const std::string prefix = type + ":";
    if (choice.size() <= prefix.size() || choice.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string number = choice.substr(prefix.size());
    if (number.size() > 6 || number.find_first_not_of("0123456789") != std::string::npos) break;
    int n = std::stoi(number);
    for (const DeviceInfo& device : devices) {
      if (device.type == type && n-- == 0) return device;
    }
    throw Error("--device " + spec + ": there is no " + type + " number " + number +
                " (counting from 0); " + advice);
  }
  int platform = -1, index = -1;
  if (ParseIndices(choice, &platform, &index)) {
    for (const DeviceInfo& device : devices) {
      if (device.platform_index == platform && device.device_index == index) return device;
    }
    throw Error("--device " + spec + ": no such OpenCL device; " + advice);
  }
  throw Error("--device " + spec + ": not a device spelling; " + advice);
}

std::vector<DeviceInfo> DevicesFromEnvironment() {
  const char* env = std::getenv("SDMVS_DEVICES");
  const std::string value = env ? env : "";
  if (Lower(value) == "all") return ListDevices();
  if (value.empty()) return {SelectDevice("auto")};
  // A comma-separated list of specs, each one as for --device.
  std::vector<DeviceInfo> result;
  std::stringstream list(value);
  std::string spec;
  while (std::getline(list, spec, ',')) {
    if (spec.empty()) continue;
    const DeviceInfo device = SelectDevice(spec);
    bool seen = false;
    for (const DeviceInfo& other : result) seen = seen || other.Id() == device.Id();
    if (!seen) result.push_back(device);
  }
  return result;
}

namespace ocl {

cl::Device FindClDevice(const DeviceInfo& info, cl::Platform* platform_out) {
  const std::vector<cl::Platform> platforms = Platforms();
  if (platforms.empty()) throw Error(NoPlatformMessage());
  if (info.platform_index >= 0 && info.platform_index < static_cast<int>(platforms.size())) {
    const cl::Platform& platform = platforms[info.platform_index];
    const std::vector<cl::Device> devices = DevicesOf(platform);
    if (info.device_index >= 0 && info.device_index < static_cast<int>(devices.size())) {
      const cl::Device& device = devices[info.device_index];
      // The indices are only trusted while they still name the same device.
      if (info.name.empty() || Clean(device.getInfo<CL_DEVICE_NAME>()) == info.name) {
        if (platform_out) *platform_out = platform;
        return device;
      }
    }
  }
  throw Error("OpenCL device " + info.Id() + " (" + info.name + ") is no longer present; " +
              FoundList(ListDevices()));
}

}  // namespace ocl
}  // namespace sdmvs
