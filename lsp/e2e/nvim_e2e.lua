-- End-to-end in headless Neovim (Debian's 0.7.2: vim.lsp.start_client + buf_attach_client).
-- Run: nvim --headless -u NONE -l? (0.7 has no -l) → nvim --headless -u NONE -c "luafile lsp/e2e/nvim_e2e.lua"
-- Exits 0 on success, 1 with a message on failure.
local root = vim.fn.getcwd()
local server = os.getenv("DRKL_LSP") or (root .. "/target/debug/drkl-lsp")
local starter = root .. "/examples/starter"
local file = starter .. "/rules/events.drkl"

local function fail(msg)
  io.stderr:write("nvim e2e: FAIL: " .. msg .. "\n")
  vim.cmd("cquit 1")
end

local client_id = vim.lsp.start_client({
  cmd = { server },
  root_dir = starter,
  name = "drkl",
})
if not client_id then fail("start_client returned nil") end

vim.cmd("edit " .. file)
local buf = vim.api.nvim_get_current_buf()
vim.bo[buf].filetype = "drkl"
vim.lsp.buf_attach_client(buf, client_id)

local function wait(pred, what)
  local ok = vim.wait(20000, pred, 50)
  if not ok then fail("timed out waiting for " .. what) end
end

local function errors()
  return vim.diagnostic.get(buf, { severity = vim.diagnostic.severity.ERROR })
end

wait(function()
  local c = vim.lsp.get_client_by_id(client_id)
  return c ~= nil and c.initialized
end, "initialization")

-- Type an error.
local lines = vim.api.nvim_buf_get_lines(buf, 0, -1, false)
local target
for i, l in ipairs(lines) do
  if l:find("a: TrafficParticipant", 1, true) then target = i break end
end
if not target then fail("no line to edit") end
local fixed = lines[target]
vim.api.nvim_buf_set_lines(buf, target - 1, target, false, { (fixed:gsub("TrafficParticipant", "TraficParticipant")) })
wait(function() return #errors() > 0 end, "the error diagnostic")
local d = errors()[1]
if d.lnum ~= target - 1 then fail("diagnostic on line " .. d.lnum .. ", expected " .. (target - 1)) end
if not tostring(d.message):find("TraficParticipant", 1, true) then fail("message: " .. d.message) end

-- Fix it.
vim.api.nvim_buf_set_lines(buf, target - 1, target, false, { fixed })
wait(function() return #errors() == 0 end, "the diagnostic to clear")

-- Hover.
local col = fixed:find("TrafficParticipant", 1, true)
local params = {
  textDocument = { uri = vim.uri_from_bufnr(buf) },
  position = { line = target - 1, character = col },
}
local result = vim.lsp.buf_request_sync(buf, "textDocument/hover", params, 10000)
local hover_ok = false
for _, r in pairs(result or {}) do
  if r.result and r.result.contents and tostring(r.result.contents.value):find("TrafficParticipant", 1, true) then
    hover_ok = true
  end
end
if not hover_ok then fail("hover: " .. vim.inspect(result)) end

-- Complete after "x: ".
vim.api.nvim_buf_set_lines(buf, target, target, false, { "    x: " })
local cparams = {
  textDocument = { uri = vim.uri_from_bufnr(buf) },
  position = { line = target, character = 7 },
}
local comp = vim.lsp.buf_request_sync(buf, "textDocument/completion", cparams, 10000)
local found = false
for _, r in pairs(comp or {}) do
  local items = r.result and (r.result.items or r.result) or {}
  for _, it in ipairs(items) do
    if it.label == "Vehicle" then found = true end
  end
end
if not found then fail("completion: no Vehicle") end

-- Rename a constant: its definition and its two uses. (The half-typed `x: ` line goes first:
-- a rule that does not parse blocks a rename of a name used across the rule base.)
vim.api.nvim_buf_set_lines(buf, target, target + 1, false, {})
wait(function() return #errors() == 0 end, "the diagnostics to clear again")
lines = vim.api.nvim_buf_get_lines(buf, 0, -1, false)
local const_line
for i, l in ipairs(lines) do
  if l:find("const stopped_speed", 1, true) then const_line = i break end
end
if not const_line then fail("no constant to rename") end
local rparams = {
  textDocument = { uri = vim.uri_from_bufnr(buf) },
  position = { line = const_line - 1, character = 8 },
  newName = "standstill_speed",
}
local renamed = vim.lsp.buf_request_sync(buf, "textDocument/rename", rparams, 10000)
local edits
for _, r in pairs(renamed or {}) do
  if r.result and r.result.changes then edits = r.result.changes[vim.uri_from_bufnr(buf)] end
end
if not edits or #edits ~= 3 then fail("rename: " .. vim.inspect(renamed)) end
for _, e in ipairs(edits) do
  if e.newText ~= "standstill_speed" then fail("rename edit: " .. vim.inspect(e)) end
end
-- A keyword is refused, with a message.
rparams.newName = "rule"
local refused = vim.lsp.buf_request_sync(buf, "textDocument/rename", rparams, 10000)
local said
for _, r in pairs(refused or {}) do
  if r.error then said = r.error.message end
end
if not said or not said:find("keyword", 1, true) then fail("refusal: " .. vim.inspect(refused)) end

-- The tests' lenses: each test of risks.drkl shows its result; running a lens runs the tests
-- (workspace/executeCommand), whose summary comes back as a message.
local said_messages = {}
local show_message = vim.lsp.handlers["window/showMessage"]
vim.lsp.handlers["window/showMessage"] = function(err, result, ctx, config)
  table.insert(said_messages, result.message)
  return show_message(err, result, ctx, config)
end
vim.cmd("edit " .. starter .. "/rules/risks.drkl")
local risks = vim.api.nvim_get_current_buf()
vim.bo[risks].filetype = "drkl"
vim.lsp.buf_attach_client(risks, client_id)
local function lens_titles()
  local titles = {}
  for _, l in ipairs(vim.lsp.codelens.get(risks) or {}) do table.insert(titles, l.command.title) end
  return titles
end
-- Asks for the lenses until `pred` holds for their titles. (A refresh inside vim.wait's
-- predicate would keep the event loop busy past the wait's timeout.)
local function lenses_until(pred, what)
  for _ = 1, 100 do
    vim.lsp.codelens.refresh()
    if vim.wait(200, function() return pred(lens_titles()) end, 20) then return end
  end
  fail(what .. ": " .. vim.inspect(lens_titles()))
end
-- events.drkl was edited (not saved) since the run at the start: the lenses offer a run.
lenses_until(function(t) return #t == 2 and t[1] == "▶ Run tests" end, "two lenses offering a run")
local lens = vim.lsp.codelens.get(risks)[1]
vim.api.nvim_win_set_cursor(0, { lens.range.start.line + 1, 0 })
vim.lsp.codelens.run()
wait(function()
  for _, m in ipairs(said_messages) do
    if m:find("drklc test: 2 passed, 0 failed", 1, true) then return true end
  end
  return false
end, "the test run's summary")
lenses_until(function(t)
  return #t == 2 and t[1] == "✓ passed: 3 expectations" and t[2] == "✓ passed: 2 expectations"
end, "the lenses to show the run")

print("nvim e2e: ok (diagnostic shown and cleared, hover, completion, rename, test lenses)")
vim.lsp.stop_client(client_id)
vim.cmd("qall!")
