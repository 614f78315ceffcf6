# skillweave: the two commands of the README.
#   make demo   - build everything into .venv and run the main demo (writes into out/demo/)
#   make test   - format, lint, type check (mypy --strict, stubtest), the API reference, Rust tests
#                 and the Python test suite
#   make docs   - the API reference from the docstrings (pdoc, warnings are errors) in out/docs/
# Both start from a fresh clone with only the toolchains present; a second run reuses .venv.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.skillweave-deps
OUT    ?= out

.PHONY: demo test develop system-deps lint typecheck rust-test py-test docs bench clean

# System tools used by the tests (MONA for the LTL oracle, Graphviz for DFA drawings).
# Installed with apt-get when missing and we are root; otherwise the tests that need them say so.
system-deps:
	@if ! command -v mona >/dev/null 2>&1 || ! command -v dot >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing mona and graphviz with apt-get"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mona graphviz >/dev/null) \
	      || echo "warning: apt-get could not install mona/graphviz"; \
	  else echo "warning: mona/graphviz missing and not root: install them for the LTL oracle tests"; fi; \
	fi

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip 'maturin>=1.9,<2'
	$(BIN)/python scripts/install_deps.py
	$(BIN)/maturin develop --release --quiet
	touch $(STAMP)

# Every dependency, extras included (runtime, train, plots, onnx, batch, ray, spot and the dev tools:
# the dev extra, which names all of them; scripts/install_deps.py reads them from pyproject.toml).
# Incremental: re-links the extension in place only when the Rust sources changed (the editable
# install made once above points the venv at this checkout, console script included).
develop: $(STAMP) system-deps
	$(BIN)/maturin develop --release --quiet --skip-install
	@$(BIN)/python -c "import skillweave, envs, agents; print('skillweave', skillweave.__version__, 'ready')"

demo: develop
	$(BIN)/skillweave demo --out $(OUT)/demo

lint: $(STAMP)
	cargo fmt --all --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# mypy --strict over skillweave, envs and agents ([tool.mypy] in pyproject.toml), and the stub of
# the Rust extension (skillweave/_core.pyi) against the built module.
typecheck: develop
	$(BIN)/mypy
	$(BIN)/python -m mypy.stubtest skillweave._core --allowlist stubtest_allowlist.txt

rust-test:
	cargo test --quiet

py-test: develop
	$(BIN)/pytest -q

# The API reference of every module of the three packages, generated from their docstrings
# with pdoc; any warning (an annotation or a name that does not resolve) fails the build.
docs: develop
	$(BIN)/python scripts/api_docs.py --out $(OUT)/docs

test: develop lint typecheck docs rust-test py-test

bench: develop
	$(BIN)/python scripts/bench_env.py

clean:
	rm -rf $(VENV) target $(OUT)
