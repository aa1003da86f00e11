# frinet: `make demo` runs the whole job on the bundled example; `make test` runs the tests.
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT ?= demo-out

.PHONY: install test lint demo bench clean

install: $(STAMP)

$(STAMP): pyproject.toml scripts/install.sh
	VENV=$(VENV) bash scripts/install.sh

test: $(STAMP)
	$(BIN)/pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks scripts

demo: $(STAMP)
	VENV=$(VENV) DEMO_OUT=$(DEMO_OUT) bash examples/demo.sh

# Speed benchmarks (minutes on 2 cores). Accuracy needs a dataset:
#   $(BIN)/python benchmarks/accuracy.py --data DIR [--checkpoint CKPT]
bench: $(STAMP)
	for b in synth preprocess train_throughput predict_latency; do $(BIN)/python benchmarks/$$b.py || exit 1; done

clean:
	rm -rf $(DEMO_OUT) .pytest_cache
