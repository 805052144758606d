"""End-to-end: a real LSP client (pytest-lsp) drives the `drkl-lsp` binary over stdio.

Opens a rule file of the starter rule base, types an error, sees the diagnostic, fixes it, sees
it cleared, then hovers and completes. DRKL_LSP names the server binary (default: the debug
build in target/).
"""

import os
import pathlib
import sys

import pytest
import pytest_lsp
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient

ROOT = pathlib.Path(__file__).resolve().parents[2]
STARTER = ROOT / "examples" / "starter"
SERVER = os.environ.get("DRKL_LSP", str(ROOT / "target" / "debug" / "drkl-lsp"))
RULES = STARTER / "rules" / "events.drkl"


@pytest_lsp.fixture(config=ClientServerConfig(server_command=[SERVER]))
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(
        types.InitializeParams(
            capabilities=types.ClientCapabilities(),
            root_uri=STARTER.as_uri(),
        )
    )
    yield
    await lsp_client.shutdown_session()


def position_of(text: str, needle: str, delta: int = 0) -> types.Position:
    offset = text.index(needle) + delta
    line = text.count("\n", 0, offset)
    col = offset - (text.rfind("\n", 0, offset) + 1)
    return types.Position(line=line, character=col)


async def wait_for_diagnostics(client: LanguageClient, uri: str, want_empty: bool):
    for _ in range(20):
        await client.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        diags = client.diagnostics.get(uri)
        if diags is not None and (len(diags) == 0) == want_empty:
            return diags
    raise AssertionError(f"no {'empty' if want_empty else 'error'} diagnostics for {uri}")


async def test_error_fix_hover_complete(client: LanguageClient):
    text = RULES.read_text()
    uri = RULES.as_uri()
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="drkl", version=1, text=text)
        )
    )

    # Type an error: a misspelt class.
    broken = text.replace("a: TrafficParticipant", "a: TraficParticipant", 1)
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=broken)],
        )
    )
    diags = await wait_for_diagnostics(client, uri, want_empty=False)
    assert [d.code for d in diags] == ["E0101"]
    assert "TrafficParticipant" in diags[0].message
    assert diags[0].range.start == position_of(broken, "TraficParticipant")

    # Fix it: the diagnostic is cleared.
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=3),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)],
        )
    )
    await wait_for_diagnostics(client, uri, want_empty=True)

    # Hover a class.
    hover = await client.text_document_hover_async(
        types.HoverParams(
            text_document=types.TextDocumentIdentifier(uri=uri),
            position=position_of(text, "HardBraking(a", 1),
        )
    )
    assert hover is not None and "HardBraking" in hover.contents.value
    assert "class" in hover.contents.value

    # Complete after `x: ` — classes only.
    edited = text.replace("    f: Frame\n", "    f: Frame\n    x: \n", 1)
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=4),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=edited)],
        )
    )
    result = await client.text_document_completion_async(
        types.CompletionParams(
            text_document=types.TextDocumentIdentifier(uri=uri),
            position=position_of(edited, "x: \n", 3),
        )
    )
    items = result.items if hasattr(result, "items") else result
    labels = {i.label for i in items}
    assert "Vehicle" in labels and "EgoVehicle" in labels
    assert all(i.kind == types.CompletionItemKind.Class for i in items)


async def test_rename_prepare_refuse_and_quick_fix(client: LanguageClient):
    """Rename a class from a rule file: the edit covers the open file, an unopened rule file and
    the ontology; a taken name is refused with a message; a misspelling gets its quick fix."""
    risks = STARTER / "rules" / "risks.drkl"
    text = risks.read_text()
    uri = risks.as_uri()
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="drkl", version=1, text=text)
        )
    )
    at = position_of(text, "HardBraking(lead", 2)
    prepared = await client.text_document_prepare_rename_async(
        types.PrepareRenameParams(text_document=types.TextDocumentIdentifier(uri=uri), position=at)
    )
    assert prepared.placeholder == "HardBraking"
    assert prepared.range.start == position_of(text, "HardBraking(lead")

    edit = await client.text_document_rename_async(
        types.RenameParams(
            text_document=types.TextDocumentIdentifier(uri=uri), position=at, new_name="SevereBraking"
        )
    )
    changes = edit.changes
    ontology = (STARTER / "ontology" / "starter.ofn").as_uri()
    events = (STARTER / "rules" / "events.drkl").as_uri()
    assert set(changes) == {uri, events, ontology}, changes.keys()
    assert all(e.new_text == "SevereBraking" for es in changes.values() for e in es)
    assert len(changes[ontology]) == 3  # Declaration, SubClassOf, the label's subject

    # A name the ontology already has: refused, and the message says why.
    with pytest.raises(Exception) as refused:
        await client.text_document_rename_async(
            types.RenameParams(
                text_document=types.TextDocumentIdentifier(uri=uri), position=at, new_name="Braking"
            )
        )
    assert "already a class of the ontology" in str(refused.value)

    # A misspelt class: the quick fix writes the name the diagnostic suggests.
    broken = text.replace("ego: EgoVehicle", "ego: EgoVehicel", 1)
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=broken)],
        )
    )
    diags = await wait_for_diagnostics(client, uri, want_empty=False)
    actions = await client.text_document_code_action_async(
        types.CodeActionParams(
            text_document=types.TextDocumentIdentifier(uri=uri),
            range=diags[0].range,
            context=types.CodeActionContext(diagnostics=diags),
        )
    )
    assert [a.title for a in actions] == ["Change `EgoVehicel` to `EgoVehicle`"]
    [fix] = actions[0].edit.changes[uri]
    assert fix.new_text == "EgoVehicle" and fix.range == diags[0].range


async def test_tests_run_on_command_and_show_in_lenses(client: LanguageClient):
    """`drkl.runTests` runs the rule base's tests, announces `N passed, N failed`, and each test
    gets a lens with its result."""
    risks = STARTER / "rules" / "risks.drkl"
    text = risks.read_text()
    uri = risks.as_uri()
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="drkl", version=1, text=text)
        )
    )
    await client.workspace_execute_command_async(
        types.ExecuteCommandParams(command="drkl.runTests", arguments=[])
    )
    for _ in range(20):
        if any("drklc test:" in m.message for m in client.messages):
            break
        await client.wait_for_notification(types.WINDOW_SHOW_MESSAGE)
    [summary] = [m.message for m in client.messages if "drklc test:" in m.message]
    assert summary == "drklc test: 2 passed, 0 failed"

    lenses = await client.text_document_code_lens_async(
        types.CodeLensParams(text_document=types.TextDocumentIdentifier(uri=uri))
    )
    assert [(l.range.start.line, l.command.title, l.command.command) for l in lenses] == [
        (text[: text.index("test lead_hard_braking_fires")].count("\n"), "✓ passed: 3 expectations", "drkl.runTests"),
        (
            text[: text.index("test lead_hard_braking_long_headway")].count("\n"),
            "✓ passed: 2 expectations",
            "drkl.runTests",
        ),
    ]
