"""tr-proofs: a proof assistant for TeleoR robot programs.

The layers, in the order data flows through them (docs/code-tour.md walks them):
syntax (grammars, parser) -> lang (program model, checks) -> runtime (executable
semantics) -> logic (formulas, theories, reference semantics) -> encode (Z3) ->
kernel (the only code that decides "proved") -> obligations, proof -> report -> cli.
"""

__version__ = "0.1.0"
