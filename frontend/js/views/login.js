// Sign in with a name and password (or an API token, e.g. the first admin's, printed once by
// `flightid serve`); then back to the view that asked for it.
import { ApiError, signIn } from '../api.js';
import { h, problemBox } from '../dom.js';

export async function render(root, { next }, { navigate }) {
  const name = h('input', { id: 'login-name', name: 'username', autocomplete: 'username', required: true });
  const password = h('input', { id: 'login-password', name: 'password', type: 'password', autocomplete: 'current-password' });
  const token = h('input', { id: 'login-token', name: 'token', type: 'password', autocomplete: 'off' });
  const msg = h('div', { id: 'login-message', 'aria-live': 'polite' });
  const submit = h('button', { id: 'login-submit', type: 'submit', class: 'ok' }, 'Sign in');
  const form = h('form', { class: 'login', id: 'login-form' },
    h('label', {}, 'User name', name), h('label', {}, 'Password', password),
    h('details', {}, h('summary', {}, 'Sign in with an API token instead'), h('label', {}, 'API token', token)),
    submit, msg);
  form.addEventListener('submit', async e => {
    e.preventDefault();
    submit.disabled = true;
    try {
      await signIn(token.value ? { token: token.value } : { name: name.value.trim(), password: password.value });
      navigate(next && next.startsWith('#/') && !next.startsWith('#/login') ? next : '#/');
    } catch (err) {
      submit.disabled = false;
      if (err instanceof ApiError) msg.replaceChildren(problemBox(err, 'Not signed in'));
      else throw err;
    }
  });
  root.append(h('h1', { id: 'title-login' }, 'Sign in'), form);
  name.focus();
}
