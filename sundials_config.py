"""Where SUNDIALS is: shared by setup.py (the build) and the C-level tests.

Search order: SUNDIALS_INCLUDE_DIR with SUNDIALS_LIBRARY_DIR, else the prefix
SUNDIALS_DIR, else the active conda environment, Python's prefix and the
usual system and Homebrew prefixes. A usable installation has
include/sundials/sundials_config.h and the CVODE and ARKODE libraries.
"""
import os
import re
import sys
import sysconfig

MINIMUM = (6, 4)

HELP = """
neckmodel needs SUNDIALS >= 6.4 (CVODE and ARKODE) with its headers, and could
not find it{where}.

Install it with one of:
  Debian/Ubuntu:  sudo apt-get install libsundials-dev
  conda:          conda install -c conda-forge sundials
  Homebrew:       brew install sundials

or point the build at a custom installation prefix (the folder holding
include/sundials and lib/):
  SUNDIALS_DIR=/path/to/prefix pip install .
  (or SUNDIALS_INCLUDE_DIR=... SUNDIALS_LIBRARY_DIR=... for split layouts)
"""


def candidate_prefixes(ignore_sundials_dir=False):
    """Installation prefixes to search, in order (SUNDIALS_DIR alone when set,
    unless ignore_sundials_dir)."""
    if os.environ.get("SUNDIALS_DIR") and not ignore_sundials_dir:
        return [os.environ["SUNDIALS_DIR"]]
    prefixes = [os.environ["CONDA_PREFIX"]] if os.environ.get("CONDA_PREFIX") else []
    return prefixes + [sys.prefix, "/usr/local", "/usr", "/opt/homebrew", "/opt/homebrew/opt/sundials",
                       "/usr/local/opt/sundials", "/opt/local"]


def library_dirs(prefix):
    """Existing library folders of a prefix (lib, lib64, lib/<multiarch>)."""
    multiarch = sysconfig.get_config_var("MULTIARCH") or ""
    dirs = [os.path.join(prefix, "lib"), os.path.join(prefix, "lib64")]
    if multiarch:
        dirs.append(os.path.join(prefix, "lib", multiarch))
    return [d for d in dirs if os.path.isdir(d)]


def has_library(dirs, name):
    """True if lib<name> (shared or static) is in one of dirs."""
    return any(os.path.exists(os.path.join(d, prefix + name + ext)) for d in dirs
               for prefix in ("lib", "") for ext in (".so", ".dylib", ".a", ".lib", ".dll.a"))


def search_description():
    """Where find() looked, for messages."""
    if os.environ.get("SUNDIALS_INCLUDE_DIR") and os.environ.get("SUNDIALS_LIBRARY_DIR"):
        return " in SUNDIALS_INCLUDE_DIR=%s, SUNDIALS_LIBRARY_DIR=%s" % (
            os.environ["SUNDIALS_INCLUDE_DIR"], os.environ["SUNDIALS_LIBRARY_DIR"])
    if os.environ.get("SUNDIALS_DIR"):
        return " under SUNDIALS_DIR=%s" % os.environ["SUNDIALS_DIR"]
    return " (searched: %s)" % ", ".join(candidate_prefixes())


def find():
    """The first usable installation as (include_dir, library_dirs, (major, minor), config_text), or None."""
    inc_env, lib_env = os.environ.get("SUNDIALS_INCLUDE_DIR"), os.environ.get("SUNDIALS_LIBRARY_DIR")
    if inc_env and lib_env:
        pairs = [(inc_env, [lib_env])]
    else:
        pairs = [(os.path.join(p, "include"), library_dirs(p)) for p in candidate_prefixes()]
    for inc, libs in pairs:
        config = os.path.join(inc, "sundials", "sundials_config.h")
        if not os.path.exists(config) or not has_library(libs, "sundials_cvode") \
                or not has_library(libs, "sundials_arkode"):
            continue
        with open(config) as f:
            text = f.read()
        match = re.search(r'#define\s+SUNDIALS_VERSION\s+"(\d+)\.(\d+)', text)
        version = (int(match.group(1)), int(match.group(2))) if match else (0, 0)
        return inc, libs, version, text
    return None


def libraries(version):
    """The SUNDIALS libraries the core links."""
    names = ["sundials_cvode", "sundials_arkode", "sundials_nvecserial", "sundials_sunlinsoldense",
             "sundials_sunmatrixdense"]
    return names + (["sundials_core"] if version >= (7, 0) else [])


def lapack(sundials_library_dirs=()):
    """LAPACK for the dense Newton solves: (libraries, library_dirs) or None.

    Found as liblapack + libblas in the SUNDIALS library folders or the
    system's (Debian: liblapack-dev, any BLAS such as OpenBLAS behind it),
    also when SUNDIALS itself comes from SUNDIALS_DIR.
    NECKMODEL_LAPACK=0 builds without it (SUNDIALS' own dense LU, about 8x
    slower for the neck model's Newton matrix).
    """
    if os.environ.get("NECKMODEL_LAPACK", "1") == "0":
        return None
    dirs = list(sundials_library_dirs)
    for prefix in candidate_prefixes() + candidate_prefixes(ignore_sundials_dir=True):
        dirs += [d for d in library_dirs(prefix) if d not in dirs]
    for d in dirs:
        if has_library([d], "lapack") and has_library([d], "blas"):
            return ["lapack", "blas"], [d]
    return None
