-- TORPL in Neovim 0.7 to 0.10: filetype detection and the torpl language
-- server. Put this file in ~/.config/nvim/plugin/ (or :luafile it from
-- init.lua). Neovim 0.11 and later can use vim.lsp.config instead (see the
-- torpl book, chapter Editors). `torpl` must be on the PATH.

-- Filetype detection that works before 0.8 too (0.7's vim.filetype.add is
-- used only with g:do_filetype_lua set).
vim.api.nvim_create_autocmd({ "BufRead", "BufNewFile" }, {
  pattern = "*.torpl",
  callback = function(args)
    vim.api.nvim_buf_set_option(args.buf, "filetype", "torpl")
  end,
})

local function on_attach(_, bufnr)
  -- CTRL-] (and :tag) jump to the definition, CTRL-X CTRL-O completes.
  vim.api.nvim_buf_set_option(bufnr, "tagfunc", "v:lua.vim.lsp.tagfunc")
  vim.api.nvim_buf_set_option(bufnr, "omnifunc", "v:lua.vim.lsp.omnifunc")
  vim.api.nvim_buf_set_option(bufnr, "commentstring", "# %s")
  local map = function(keys, fn)
    vim.keymap.set("n", keys, fn, { buffer = bufnr, silent = true })
  end
  -- Stock gd is Vim's own jump to a local declaration: make it LSP's.
  map("gd", vim.lsp.buf.definition)
  map("K", vim.lsp.buf.hover)
  map("gr", vim.lsp.buf.references)
  map("<leader>rn", vim.lsp.buf.rename)
  map("<leader>ca", vim.lsp.buf.code_action)
  map("<leader>f", function()
    if vim.lsp.buf.format then
      vim.lsp.buf.format()
    else
      vim.lsp.buf.formatting_sync()
    end
  end)
end

local client_id = nil

vim.api.nvim_create_autocmd("FileType", {
  pattern = "torpl",
  callback = function(args)
    if client_id == nil or vim.lsp.get_client_by_id(client_id) == nil then
      client_id = vim.lsp.start_client({
        name = "torpl",
        cmd = { "torpl", "lsp" },
        root_dir = vim.fn.getcwd(),
        on_attach = on_attach,
      })
    end
    if client_id then
      vim.lsp.buf_attach_client(args.buf, client_id)
    end
  end,
})
