-- A real client over real stdio: headless Neovim (0.7 and later) with the
-- set-up of torpl.lua beside this file, on the mill-lathe program. Run from
-- the repository's root, with `torpl` on the PATH:
--   nvim --headless --clean -u NONE -c "luafile editors/neovim/test.lua"
-- It opens the program, waits for its diagnostics, misspells `parking` and
-- sees E1002, completes after `MOVE EMPTY TO `, applies the did-you-mean
-- code action, formats, and jumps to a definition with CTRL-]. Exits 0 when
-- all hold, else 1 with the reason on standard error.

local function say(msg)
  io.stderr:write("nvim: " .. msg .. "\n")
end

local function fail(msg)
  say("FAILED: " .. msg)
  vim.cmd("cquit 1")
end

local function check(ok, msg)
  if not ok then
    error(msg, 2)
  end
end

local published = 0
local function run()
  vim.o.hidden = true
  dofile("editors/neovim/torpl.lua")
  local default = vim.lsp.handlers["textDocument/publishDiagnostics"]
  vim.lsp.handlers["textDocument/publishDiagnostics"] = function(err, result, ctx, config)
    published = published + 1
    return default(err, result, ctx, config)
  end

  local program = "programs/mill-lathe/line_service.torpl"
  local original = vim.fn.readfile(program)
  vim.cmd("edit " .. program)
  local buf = vim.api.nvim_get_current_buf()
  check(vim.bo[buf].filetype == "torpl", "the filetype is detected: " .. vim.bo[buf].filetype)
  check(vim.wait(30000, function() return #vim.lsp.buf_get_clients(buf) == 1 end, 20), "torpl lsp attaches")
  local client = vim.lsp.buf_get_clients(buf)[next(vim.lsp.buf_get_clients(buf))]
  check(vim.wait(30000, function() return published > 0 end, 20), "diagnostics are published")
  check(#vim.diagnostic.get(buf) == 0, "the program is clean")
  say("opened, " .. published .. " publish(es), no diagnostics")

  -- Misspell parking.
  local line = nil
  for i, l in ipairs(original) do
    if l == "MOVE EMPTY FROM parking TO M[0]" then line = i end
  end
  check(line, "the first move")
  vim.api.nvim_buf_set_lines(buf, line - 1, line, false, { "MOVE EMPTY FROM parkng TO M[0]" })
  local function code_of(d)
    return d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code)
  end
  local e1002 = nil
  check(vim.wait(30000, function()
    for _, d in ipairs(vim.diagnostic.get(buf)) do
      if code_of(d) == "E1002" then e1002 = d end
    end
    return e1002 ~= nil
  end, 20), "E1002 after misspelling parking")
  say("E1002: " .. e1002.message:gsub("\n.*", ""))

  -- Complete after `MOVE EMPTY TO `.
  local last = vim.api.nvim_buf_line_count(buf)
  vim.api.nvim_buf_set_lines(buf, last, last, false, { "MOVE EMPTY TO " })
  local params = {
    textDocument = vim.lsp.util.make_text_document_params(buf),
    position = { line = last, character = 14 },
  }
  local answers = vim.lsp.buf_request_sync(buf, "textDocument/completion", params, 10000)
  local labels = {}
  for _, a in pairs(answers or {}) do
    local items = a.result and (a.result.items or a.result) or {}
    for _, item in ipairs(items) do labels[item.label] = true end
  end
  check(labels["parking"] and labels["A"] and labels["M["], "completion offers parking, A and M[")
  vim.api.nvim_buf_set_lines(buf, last, last + 1, false, {})
  say("completion after MOVE EMPTY TO: parking, A, M[, ...")

  -- The did-you-mean code action.
  -- The diagnostic in the protocol's form (0.7 keeps only its code in user_data).
  local lsp_diag = {
    range = { start = { line = e1002.lnum, character = e1002.col }, ["end"] = { line = e1002.end_lnum, character = e1002.end_col } },
    code = "E1002", message = e1002.message, severity = 1, source = "torpl",
  }
  local ca_params = {
    textDocument = vim.lsp.util.make_text_document_params(buf),
    range = lsp_diag.range,
    context = { diagnostics = { lsp_diag } },
  }
  local actions = vim.lsp.buf_request_sync(buf, "textDocument/codeAction", ca_params, 10000)
  local applied = false
  for _, a in pairs(actions or {}) do
    for _, action in ipairs(a.result or {}) do
      if action.title == "replace with `parking`" then
        vim.lsp.util.apply_workspace_edit(action.edit, client.offset_encoding or "utf-16")
        applied = true
      end
    end
  end
  check(applied, "the did-you-mean action: " .. vim.inspect(actions))
  check(vim.api.nvim_buf_get_lines(buf, line - 1, line, false)[1] == original[line], "parking is back")
  check(vim.wait(30000, function() return #vim.diagnostic.get(buf) == 0 end, 20), "no diagnostics after the fix")
  say("code action applied: " .. original[line])

  -- Format a line out of the canonical layout.
  vim.api.nvim_buf_set_lines(buf, line - 1, line, false, { "move   empty from parking to M[ 0 ]" })
  if vim.lsp.buf.format then
    vim.lsp.buf.format({ timeout_ms = 10000 })
  else
    vim.lsp.buf.formatting_sync(nil, 10000)
  end
  local now = vim.api.nvim_buf_get_lines(buf, 0, -1, false)
  check(table.concat(now, "\n") == table.concat(original, "\n"), "formatting gives the canonical program")
  say("formatted")

  -- CTRL-] on M[0]: the definition of the feeder in the cell file.
  vim.api.nvim_win_set_cursor(0, { line, 28 })
  vim.cmd("execute \"normal! \\<C-]>\"")
  check(vim.wait(10000, function() return vim.fn.expand("%:t") == "mill-lathe.cell.toml" end, 20),
    "CTRL-] jumps to the cell file, not " .. vim.fn.expand("%:t"))
  local at = vim.api.nvim_get_current_line()
  check(at:match('^name = "I"'), "on the feeder's name: " .. at)
  say("CTRL-] on M[0]: " .. vim.fn.expand("%:t") .. ": " .. at)
  say("all passed (" .. published .. " publishes)")
end

local ok, err = pcall(run)
if ok then
  vim.cmd("qall!")
else
  fail(tostring(err))
end
