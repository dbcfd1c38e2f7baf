"""Editor support: the Pygments lexer (:mod:`.lexer`) and the language server
(:mod:`.server`, started by ``tr-prove lsp``)."""
