-- DRKL in Neovim ≥ 0.7 (Debian ships 0.7.2, which has no vim.lsp.start: this uses
-- vim.lsp.start_client + vim.lsp.buf_attach_client).
--
-- Install: copy to ~/.config/nvim/lua/drkl.lua and add `require("drkl").setup()` to init.lua,
-- or `:luafile editors/nvim/drkl.lua` then `:lua require_drkl.setup()`.
local M = {}

local function find_root(path)
  local dir = vim.fn.fnamemodify(path, ":p:h")
  while dir ~= "/" and dir ~= "" do
    if vim.fn.filereadable(dir .. "/drkl.toml") == 1 then return dir end
    dir = vim.fn.fnamemodify(dir, ":h")
  end
  return vim.fn.getcwd()
end

local clients = {}

-- opts.cmd: the server command ({ "drkl-lsp" }); opts.run_tests: "onSave" (the default: the
-- rule base's tests run at the start and after each save) or "onCommand" (only from a lens).
function M.setup(opts)
  opts = opts or {}
  local cmd = opts.cmd or { "drkl-lsp" }
  local init_options = { runTests = opts.run_tests or "onSave" }
  vim.cmd([[autocmd BufRead,BufNewFile *.drkl setfiletype drkl]])
  -- The ontology's files too: hover, highlights, references and renames of a term from there.
  vim.cmd([[autocmd BufRead,BufNewFile *.ofn setfiletype ofn]])
  vim.api.nvim_create_autocmd("FileType", {
    pattern = { "drkl", "ofn" },
    callback = function(args)
      local root = find_root(vim.api.nvim_buf_get_name(args.buf))
      local id = clients[root]
      if not id then
        id = vim.lsp.start_client({
          name = "drkl",
          cmd = cmd,
          root_dir = root,
          init_options = init_options,
        })
        clients[root] = id
      end
      if id then vim.lsp.buf_attach_client(args.buf, id) end
      if vim.bo[args.buf].filetype == "drkl" then
        -- Each test's lens shows its last result (`:lua vim.lsp.codelens.run()` on its line
        -- runs the tests). Neovim 0.7 does not take the server's refresh requests, so the
        -- lenses are asked for again as the editor goes idle.
        vim.api.nvim_create_autocmd({ "BufEnter", "CursorHold", "InsertLeave", "BufWritePost" }, {
          buffer = args.buf,
          callback = function() vim.lsp.codelens.refresh() end,
        })
      end
      vim.bo[args.buf].commentstring = vim.bo[args.buf].filetype == "ofn" and "# %s" or "// %s"
    end,
  })
end

require_drkl = M
return M
