#!/usr/bin/env bash
# Installs what delmesh needs, and only what is missing: safe to run again and again. One
# line per step.
#
#   bash scripts/setup.sh --for main   what building and serving the demo needs
#                                      (scripts/main.sh): the wasm32 target and
#                                      wasm-bindgen-cli; no npm, Debian or python package
#   bash scripts/setup.sh [--for test] everything a test needs as well (scripts/test.sh):
#                                      wasm-pack (`wasm-pack test`), chromium and
#                                      chromium-driver, the X11/OpenGL libraries gmsh's
#                                      library loads, the npm devDependencies
#                                      (playwright-core, typescript, vite), python meshio, gmsh
#
# Expects a Debian machine with rustup + cargo, node, python3 and apt (npm and apt only for
# the tests). Runs as root as it is, or as a user with sudo for the apt step. On a fresh
# machine `--for main` takes about 2-5 minutes (cargo builds wasm-bindgen-cli), `--for test`
# a few more (wasm-pack, apt, pip); later runs take a second.
#
# Installers' own output goes to target/setup-logs/; on failure its tail is printed.
set -euo pipefail

FOR=test
while [ $# -gt 0 ]; do
    case $1 in
        --for)
            [ $# -ge 2 ] || { echo "[setup] error: --for needs main or test" >&2; exit 2; }
            FOR=$2
            shift 2
            ;;
        --for=*)
            FOR=${1#--for=}
            shift
            ;;
        *)
            echo "usage: bash scripts/setup.sh [--for main|test]" >&2
            exit 2
            ;;
    esac
done
case $FOR in
    main | test) ;;
    *) echo "[setup] error: --for $FOR: expected main or test" >&2; exit 2 ;;
esac

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

# Debian packages, tests only: chromium and its WebDriver for the browser tests; the shared
# libraries that the pip package gmsh's library loads (OpenGL, X11; gmsh opens the .msh
# files in tests/msh.rs without a display).
APT_PACKAGES=()
if [ "$FOR" = test ]; then
    APT_PACKAGES+=(chromium chromium-driver
        libgl1 libglu1-mesa libopengl0 libgomp1 libfontconfig1 libxrender1 libxcursor1 libxft2 libxinerama1)
fi
# wasm-opt is not Debian's (binaryen 108 breaks wasm-bindgen's externref table, DEVELOPERS.md):
# scripts/build-wasm.sh runs npm's binaryen, installed below (--for main too).

LOG_DIR="target/setup-logs"
START=$SECONDS
say() { echo "[setup] $*"; }
say "for $FOR"

die() {
    echo "[setup] error: $*" >&2
    exit 1
}

# run_logged NAME CMD...: runs CMD with its output in $LOG_DIR/NAME.log; on failure prints
# the log's tail and stops.
run_logged() {
    local name=$1
    shift
    mkdir -p "$LOG_DIR"
    local log="$LOG_DIR/$name.log"
    if ! "$@" >"$log" 2>&1; then
        echo "[setup] error: '$*' failed; last lines of $log:" >&2
        tail -n 40 "$log" >&2
        exit 1
    fi
}

# as_root CMD...: CMD as root (directly when root, else through sudo).
as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo "$@"
    else
        die "'$*' needs root: run this script as root or install sudo"
    fi
}

# --- Rust toolchain -------------------------------------------------------------------------
command -v cargo >/dev/null 2>&1 || die "cargo not found: install Rust with rustup first"
command -v rustup >/dev/null 2>&1 || die "rustup not found: it is needed to add the wasm32 target"

if rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    say "rust target wasm32-unknown-unknown: present"
else
    say "adding rust target wasm32-unknown-unknown"
    run_logged rustup-target rustup target add wasm32-unknown-unknown
fi

# --- Debian packages ------------------------------------------------------------------------
missing=()
for p in "${APT_PACKAGES[@]+"${APT_PACKAGES[@]}"}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if [ ${#APT_PACKAGES[@]} -eq 0 ]; then
    say "debian packages: none needed"
elif [ ${#missing[@]} -eq 0 ]; then
    say "debian packages ${APT_PACKAGES[*]}: present"
else
    say "installing debian packages: ${missing[*]} (apt-get update first, ~1-2 min)"
    run_logged apt-update as_root env DEBIAN_FRONTEND=noninteractive apt-get update
    run_logged apt-install as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
fi

# --- wasm-pack (tests only: `wasm-pack test`; the package is built without it) ---------------
if [ "$FOR" = main ]; then
    :
elif command -v wasm-pack >/dev/null 2>&1; then
    say "wasm-pack: present ($(wasm-pack --version))"
else
    say "installing wasm-pack (first run only, ~2-4 min)"
    run_logged wasm-pack cargo install wasm-pack --locked
fi

# --- wasm-bindgen-cli -----------------------------------------------------------------------
# wasm-bindgen-cli must have exactly the version of the wasm-bindgen crate in Cargo.lock.
# scripts/build-wasm.sh runs it; on PATH, `wasm-pack test` uses it (and its test runner)
# instead of trying to download a prebuilt one.
BINDGEN_VERSION=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
[ -n "$BINDGEN_VERSION" ] || die "no wasm-bindgen entry in Cargo.lock"
if [ "$(wasm-bindgen --version 2>/dev/null || true)" = "wasm-bindgen $BINDGEN_VERSION" ] \
    && command -v wasm-bindgen-test-runner >/dev/null 2>&1; then
    say "wasm-bindgen-cli $BINDGEN_VERSION: present"
else
    say "installing wasm-bindgen-cli $BINDGEN_VERSION (first run only, ~2-5 min)"
    # Its own Cargo.lock first; if the registry lacks a version locked there, let cargo
    # resolve (as wasm-pack itself would).
    mkdir -p "$LOG_DIR"
    if ! cargo install wasm-bindgen-cli --version "$BINDGEN_VERSION" --locked --force \
        >"$LOG_DIR/wasm-bindgen-cli-locked.log" 2>&1; then
        run_logged wasm-bindgen-cli cargo install wasm-bindgen-cli --version "$BINDGEN_VERSION" --force
    fi
fi

# --- npm ------------------------------------------------------------------------------------
command -v node >/dev/null 2>&1 || die "node not found: install Node.js 20.19 or later"
command -v npm >/dev/null 2>&1 || die "npm not found: install it with Node.js"
# wasm-opt for scripts/build-wasm.sh: npm's binaryen (a WebAssembly build of it, run by node),
# pinned, in its own folder (not a package dependency: only the build runs it).
BINARYEN_VERSION=$(sed -n 's/^BINARYEN_VERSION=//p' scripts/build-wasm.sh)
BINARYEN_DIR=target/tools/binaryen
if [ "$(node -p "try { require('./$BINARYEN_DIR/node_modules/binaryen/package.json').version } catch (e) { '' }")" = "$BINARYEN_VERSION" ]; then
    say "binaryen $BINARYEN_VERSION (npm, wasm-opt): present"
else
    say "installing binaryen $BINARYEN_VERSION (npm, for wasm-opt; ~15 MB)"
    mkdir -p "$BINARYEN_DIR"
    run_logged binaryen npm install --prefix "$BINARYEN_DIR" --no-audit --no-fund --no-save "binaryen@$BINARYEN_VERSION"
fi
# Building and serving need node alone (wasm-pack, scripts/prepack.mjs, scripts/serve.mjs use
# no npm package); the npm devDependencies are the tests' (playwright-core, typescript, vite).
if [ "$FOR" = main ]; then
    say "npm packages: not needed to build and serve (the tests install them)"
    say "done in $((SECONDS - START)) s"
    exit 0
fi
command -v npm >/dev/null 2>&1 || die "npm not found: install it with Node.js"
# Vite 8 (a devDependency, for the browser tests) needs node ^20.19 or >= 22.12.
node -e '
    const [a, b] = process.versions.node.split(".").map(Number);
    process.exit(a > 22 || (a === 22 && b >= 12) || (a === 20 && b >= 19) ? 0 : 1);' \
    || die "node $(node --version) is too old: the npm devDependencies need ^20.19 or >= 22.12"
if [ -f package.json ] && [ -f package-lock.json ]; then
    has_deps=$(node -e '
        const p = require("./package.json");
        const n = ["dependencies", "devDependencies", "optionalDependencies"]
            .reduce((s, k) => s + Object.keys(p[k] || {}).length, 0);
        console.log(n > 0 ? "yes" : "no");')
    if [ "$has_deps" = "no" ]; then
        say "npm packages: none declared in package.json"
    elif [ -f node_modules/.package-lock.json ] && [ ! package-lock.json -nt node_modules/.package-lock.json ]; then
        say "npm packages: up to date"
    elif [ -d node_modules ] && npm ls --depth=0 >/dev/null 2>&1; then
        # A fresh checkout's package-lock.json is newer than an older install that satisfies it.
        say "npm packages: up to date (npm ls)"
    elif [ -L node_modules ]; then
        # npm ci would empty the folder the link points to (another checkout's) before
        # replacing the link: never do that.
        die "node_modules is a link to $(readlink node_modules) whose packages do not match package-lock.json: run npm ci there, or remove the link"
    else
        say "installing npm packages (npm ci)"
        run_logged npm-ci npm ci --no-audit --no-fund
    fi
fi

# --- python ---------------------------------------------------------------------------------
command -v python3 >/dev/null 2>&1 || die "python3 not found"
# meshio reads the written files back (tests/mesh.rs, tests/msh.rs); gmsh's Python module
# (it carries gmsh itself) opens the .msh files in tests/msh.rs.
py_missing=()
for m in meshio gmsh; do
    python3 -c "import $m" >/dev/null 2>&1 || py_missing+=("$m")
done
if [ ${#py_missing[@]} -eq 0 ]; then
    say "python meshio, gmsh: present"
else
    say "installing python packages ${py_missing[*]} (pip)"
    if ! python3 -m pip --version >/dev/null 2>&1; then
        run_logged apt-pip as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y python3-pip
    fi
    # Debian's own python3 refuses pip installs outside a venv (PEP 668) unless told.
    mkdir -p "$LOG_DIR"
    if ! python3 -m pip install "${py_missing[@]}" >"$LOG_DIR/pip.log" 2>&1; then
        run_logged pip python3 -m pip install --break-system-packages "${py_missing[@]}"
    fi
    for m in "${py_missing[@]}"; do
        python3 -c "import $m" || die "$m installed but 'import $m' fails"
    done
fi

say "done in $((SECONDS - START)) s"
