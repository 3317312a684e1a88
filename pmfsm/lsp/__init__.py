"""`pmfsm lsp`: a Language Server Protocol server for `.fsm` and YAML gait and reflex specs.

Built on pygls and lsprotocol (the `[lsp]` extra). Every answer comes from the compiler's
own front end: the diagnostics are those of `pmfsm compile --check` (`pmfsm.dsl.loader`
and `pmfsm.dsl.properties.prove`, the model checker), formatting is `pmfsm fmt`
(`pmfsm.dsl.fmt`), key docs come from the schema (`pmfsm.dsl.schema`). One module per job:

    positions  compiler spans (1-based code points) <-> LSP ranges (0-based, UTF-16 ...)
    workspace  the open documents: text, path, which gaits include which reflexes
    analysis   one check of a document (with its includes, model checker timed apart)
    convert    compiler diagnostics -> LSP diagnostics (includes, counterexamples)
    words      the word under the cursor and the statement it stands in
    hover, complete, navigate, actions, formatting   the features
    server     the pygls server: handlers, coalesced checks, contained failures

Like `pmfsm compile --check` it stays on the light import path: never torch or MuJoCo.
"""
